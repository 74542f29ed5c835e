//! Shared helpers of the constraint tests: a seeded generator, random compliance matrices and
//! checks of each law at a solution.
#![allow(dead_code)]

use nalgebra::DMatrix;
use needlers_core::constraints::Law;

/// SplitMix64: small, seeded, reproducible.
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let unit = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * unit
    }

    pub fn vector(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
}

/// `W = B B^T / m + eps I` with `B` uniform in [-1, 1): symmetric positive definite, with a
/// condition number that shrinks as `eps` grows. Scaled by `scale` (m/N).
pub fn random_spd(rng: &mut SplitMix, m: usize, eps: f64, scale: f64) -> DMatrix<f64> {
    let b = DMatrix::from_fn(m, m, |_, _| rng.uniform(-1.0, 1.0));
    let w = (&b * b.transpose()) / m as f64 + DMatrix::identity(m, m) * eps;
    // Exact symmetry (the product is symmetric only up to round-off).
    (&w + w.transpose()) * (0.5 * scale)
}

/// `delta_free + W lambda`.
pub fn delta_of(w: &DMatrix<f64>, delta_free: &[f64], lambda: &[f64]) -> Vec<f64> {
    let l = nalgebra::DVector::from_column_slice(lambda);
    let wl = w * l;
    delta_free
        .iter()
        .zip(wl.iter())
        .map(|(a, b)| a + b)
        .collect()
}

/// Checks every block's law at (`delta`, `lambda`) with gap tolerance `td` (m) and force
/// tolerance `tf` (N); returns a description of the first violation.
pub fn check_laws(
    laws: &[Law],
    delta: &[f64],
    lambda: &[f64],
    td: f64,
    tf: f64,
) -> Result<(), String> {
    let mut o = 0;
    for (b, law) in laws.iter().enumerate() {
        let d = &delta[o..o + law.rows()];
        let l = &lambda[o..o + law.rows()];
        let fail = |what: &str| {
            Err(format!(
                "block {b} {law:?}: {what}; delta {d:?} lambda {l:?}"
            ))
        };
        match *law {
            Law::Bilateral => {
                if d[0].abs() > td {
                    return fail("held row moved");
                }
            }
            Law::Unilateral => {
                if d[0] < -td || l[0] < -tf || (l[0] > tf && d[0].abs() > td) {
                    return fail("complementarity violated");
                }
            }
            Law::ThresholdSlide { limit } => {
                check_threshold(d[0], l[0], limit, td, tf).or_else(|e| fail(&e))?
            }
            Law::AxialThreshold { limit } => {
                if d[1].abs() > td || d[2].abs() > td {
                    return fail("lateral rows moved");
                }
                check_threshold(d[0], l[0], limit, td, tf).or_else(|e| fail(&e))?;
            }
            Law::AxialRange { lower, upper } => {
                if d[1].abs() > td || d[2].abs() > td {
                    return fail("lateral rows moved");
                }
                if l[0] < lower - tf || l[0] > upper + tf {
                    return fail("axial force outside its range");
                }
                // Sliding forward (d > 0) only at the lower bound, backward only at the upper.
                if (d[0] > td && (l[0] - lower).abs() > tf)
                    || (d[0] < -td && (l[0] - upper).abs() > tf)
                {
                    return fail("sliding away from the bound that opposes the slide");
                }
            }
            Law::CoulombFriction { mu } => {
                if d[0] < -td || l[0] < -tf || (l[0] > tf && d[0].abs() > td) {
                    return fail("normal complementarity violated");
                }
                let lt = l[1].hypot(l[2]);
                let dt = d[1].hypot(d[2]);
                if lt > mu * l[0] + tf {
                    return fail("outside the friction cone");
                }
                if l[0] > tf && dt > td {
                    // Slipping: on the cone boundary, force anti-parallel to the slip.
                    if (lt - mu * l[0]).abs() > tf {
                        return fail("slipping inside the cone");
                    }
                    let cos = (l[1] * d[1] + l[2] * d[2]) / (lt * dt);
                    if cos > -1.0 + 1e-8 {
                        return fail("friction does not oppose the slip");
                    }
                }
            }
        }
        o += law.rows();
    }
    Ok(())
}

fn check_threshold(d: f64, l: f64, limit: f64, td: f64, tf: f64) -> Result<(), String> {
    if l.abs() > limit + tf {
        return Err("force above the threshold".into());
    }
    if d.abs() > td && ((l.abs() - limit).abs() > tf || l * d > 0.0) {
        return Err("sliding below the threshold or with the force along the slide".into());
    }
    Ok(())
}
