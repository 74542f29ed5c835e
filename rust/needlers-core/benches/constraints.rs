//! Constraint solve timings at needle-insertion sizes: a tip block plus one three-row block per
//! coupling point (110 mm of path at 3 mm spacing is 37 points, 111 rows).
//!
//! Run: `cargo bench -p needlers-core --bench constraints`. Prints median times.

use std::time::Instant;

use nalgebra::DMatrix;
use needlers_core::constraints::{ConstraintSolver, Law, SolverSettings};

/// SplitMix64 for reproducible inputs.
struct SplitMix(u64);

impl SplitMix {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// A compliance whose coupling decays with the distance between coupling points, as on a
/// soft body, m/N.
fn needle_like(points: usize, rng: &mut SplitMix) -> (DMatrix<f64>, Vec<f64>, Vec<Law>) {
    let m = 3 * points;
    let b = DMatrix::from_fn(m, m, |i, j| {
        let dist = (i / 3).abs_diff(j / 3) as f64;
        rng.uniform(-1.0, 1.0) * (-dist / 3.0).exp()
    });
    let w = (&b * b.transpose()) * (0.02 / m as f64) + DMatrix::identity(m, m) * 0.01;
    let w = (&w + w.transpose()) * 0.5;
    let delta_free = (0..m).map(|_| rng.uniform(-1e-4, 1e-4)).collect();
    let mut laws = vec![Law::AxialThreshold { limit: 0.15 }];
    laws.extend(std::iter::repeat_n(
        Law::AxialThreshold { limit: 0.005 },
        points - 1,
    ));
    (w, delta_free, laws)
}

fn median_us(samples: &mut [f64]) -> f64 {
    samples.sort_by(f64::total_cmp);
    samples[samples.len() / 2]
}

fn main() {
    let mut rng = SplitMix(1);
    for points in [10, 37] {
        let (w, delta_free, laws) = needle_like(points, &mut rng);
        let m = w.nrows();
        let mut solver = ConstraintSolver::new(SolverSettings::default()).unwrap_or_else(|e| {
            eprintln!("{e}");
            std::process::exit(1)
        });
        let bilateral = vec![Law::Bilateral; m];
        let mut lambda = vec![0.0; m];
        let mut cold = Vec::new();
        let mut warm = Vec::new();
        let mut direct = Vec::new();
        let mut iterations = (0, 0);
        for _ in 0..51 {
            lambda.fill(0.0);
            let t = Instant::now();
            let r = solver.solve(&w, &delta_free, &laws, &mut lambda);
            cold.push(t.elapsed().as_secs_f64() * 1e6);
            // Next step: the same problem moved slightly, warm-started from this one.
            let next: Vec<f64> = delta_free.iter().map(|d| d * 1.01).collect();
            let t = Instant::now();
            let r2 = solver.solve(&w, &next, &laws, &mut lambda);
            warm.push(t.elapsed().as_secs_f64() * 1e6);
            if let (Ok(r), Ok(r2)) = (r, r2) {
                iterations = (r.iterations, r2.iterations);
            }
            let t = Instant::now();
            let _ = solver.solve(&w, &delta_free, &bilateral, &mut lambda);
            direct.push(t.elapsed().as_secs_f64() * 1e6);
        }
        println!(
            "m = {m:3} rows: Gauss-Seidel cold {:8.1} us ({} sweeps), warm {:8.1} us ({} sweeps), \
             direct Cholesky (all bilateral) {:8.1} us",
            median_us(&mut cold),
            iterations.0,
            median_us(&mut warm),
            iterations.1,
            median_us(&mut direct)
        );
    }
}
