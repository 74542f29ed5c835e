//! A trained extreme learning machine evaluated natively, so that a learned controller's command
//! costs microseconds inside the step instead of a round trip through NumPy.
//!
//! The network is the inference form the Python `ELMRegressor` folds its standardisation into:
//! `y = g(x W + b) B + c`, with `g` either `tanh` (a sigmoid network is folded to `tanh` with its
//! halves absorbed) or `max(0, z)`. Training, saving and loading stay in Python; this holds only the
//! folded arrays.

use nalgebra::Vector3;

use crate::error::{NeedlersError, Result};

/// Inputs of the learned controller: effector position (mm, 3) then tip-to-target error (mm, 3).
pub const ELM_INPUTS: usize = 6;
/// Outputs: the base displacement of the step (mm, 3).
pub const ELM_OUTPUTS: usize = 3;

/// Hidden-layer nonlinearity of the folded network.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElmActivation {
    /// `tanh(z)` (sigmoid networks fold to it).
    Tanh,
    /// `max(0, z)`.
    Relu,
}

/// A folded ELM: `y = g(clip(x) W + b) B + c` for `x` = (effector mm, error mm).
///
/// The weights are stored so that every loop of the evaluation runs over contiguous neurons (which the
/// compiler vectorises): one row of `W` per input, one row of `B^T` per output.
#[derive(Debug, Clone, PartialEq)]
pub struct ElmPolicy {
    /// `W`: `ELM_INPUTS` rows of `hidden` weights.
    input_weights: Vec<Vec<f64>>,
    biases: Vec<f64>,
    /// `B^T`: `ELM_OUTPUTS` rows of `hidden` weights.
    output_weights: Vec<Vec<f64>>,
    offset: [f64; ELM_OUTPUTS],
    /// Per-input bounds the inputs are clipped to before the first layer (the training range).
    clip: Option<([f64; ELM_INPUTS], [f64; ELM_INPUTS])>,
    activation: ElmActivation,
}

/// Neurons evaluated per block (a stack buffer of pre-activations).
const BLOCK: usize = 64;

fn finite_all(name: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(NeedlersError::invalid(
            name,
            format!("{} at index {i}", values[i]),
            "finite values",
        )),
    }
}

impl ElmPolicy {
    /// A policy from the folded arrays: `input_weights` (`ELM_INPUTS x hidden`, row-major: input `i`,
    /// neuron `j` at `i * hidden + j`), `biases` (`hidden`), `output_weights` (`hidden x ELM_OUTPUTS`,
    /// row-major), `offset` (`ELM_OUTPUTS`), optional `clip` bounds (lower, upper, each `ELM_INPUTS`).
    /// Errors name the array and say what was expected: wrong sizes, non-finite values, no neurons,
    /// a lower clip bound above its upper one.
    pub fn new(
        input_weights: &[f64],
        biases: &[f64],
        output_weights: &[f64],
        offset: &[f64],
        clip: Option<(&[f64], &[f64])>,
        activation: ElmActivation,
    ) -> Result<ElmPolicy> {
        let hidden = biases.len();
        if hidden == 0 {
            return Err(NeedlersError::invalid(
                "biases",
                "0 neurons",
                "at least one hidden neuron",
            ));
        }
        let sized = |name: &str, got: usize, want: usize| {
            if got == want {
                Ok(())
            } else {
                Err(NeedlersError::invalid(
                    name,
                    format!("{got} values"),
                    &format!("{want} values for {hidden} hidden neurons"),
                ))
            }
        };
        sized("input_weights", input_weights.len(), ELM_INPUTS * hidden)?;
        sized("output_weights", output_weights.len(), hidden * ELM_OUTPUTS)?;
        sized("offset", offset.len(), ELM_OUTPUTS)?;
        for (name, values) in [
            ("input_weights", input_weights),
            ("biases", biases),
            ("output_weights", output_weights),
            ("offset", offset),
        ] {
            finite_all(name, values)?;
        }
        let clip = match clip {
            None => None,
            Some((lo, hi)) => {
                sized("clip lower bounds", lo.len(), ELM_INPUTS)?;
                sized("clip upper bounds", hi.len(), ELM_INPUTS)?;
                finite_all("clip lower bounds", lo)?;
                finite_all("clip upper bounds", hi)?;
                if let Some(i) = (0..ELM_INPUTS).find(|&i| lo[i] > hi[i]) {
                    return Err(NeedlersError::invalid(
                        "clip bounds",
                        format!("lower {} above upper {} for input {i}", lo[i], hi[i]),
                        "lower bounds at or below the upper ones",
                    ));
                }
                let mut l = [0.0; ELM_INPUTS];
                let mut h = [0.0; ELM_INPUTS];
                l.copy_from_slice(lo);
                h.copy_from_slice(hi);
                Some((l, h))
            }
        };
        let input_weights = input_weights.chunks(hidden).map(<[f64]>::to_vec).collect();
        let output_weights = (0..ELM_OUTPUTS)
            .map(|k| {
                (0..hidden)
                    .map(|j| output_weights[j * ELM_OUTPUTS + k])
                    .collect()
            })
            .collect();
        Ok(ElmPolicy {
            input_weights,
            biases: biases.to_vec(),
            output_weights,
            offset: std::array::from_fn(|k| offset[k]),
            clip,
            activation,
        })
    }

    /// Hidden neurons.
    pub fn hidden(&self) -> usize {
        self.biases.len()
    }

    /// The network's output for `x` (effector mm, error mm). Inputs outside the clip bounds are
    /// clipped; a non-finite input is an error naming it.
    pub fn predict(&self, x: &[f64; ELM_INPUTS]) -> Result<[f64; ELM_OUTPUTS]> {
        finite_all("ELM input (effector mm, error mm)", x)?;
        let mut v = *x;
        if let Some((lo, hi)) = &self.clip {
            for i in 0..ELM_INPUTS {
                v[i] = v[i].clamp(lo[i], hi[i]);
            }
        }
        #[cfg(target_arch = "x86_64")]
        if crate::cpu::has_avx2_fma() {
            // SAFETY: the CPU has just been checked for the features the function is compiled with.
            return Ok(unsafe { self.evaluate_avx2(&v) });
        }
        Ok(self.evaluate(&v))
    }

    /// The network on clipped inputs, compiled for AVX2: four lanes instead of SSE2's two (Rust does
    /// not fuse `a * b + c` by itself, so the results equal the baseline build's).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn evaluate_avx2(&self, v: &[f64; ELM_INPUTS]) -> [f64; ELM_OUTPUTS] {
        self.evaluate(v)
    }

    /// The network on clipped inputs; inlined into each caller, so it is compiled for its features.
    #[inline(always)]
    fn evaluate(&self, v: &[f64; ELM_INPUTS]) -> [f64; ELM_OUTPUTS] {
        let hidden = self.hidden();
        let mut z = [0.0; BLOCK];
        // Per-output partial sums by position in the block: element-wise updates vectorise, where one
        // running sum per output would be a chain of dependent additions.
        let mut partial = [[0.0; BLOCK]; ELM_OUTPUTS];
        for start in (0..hidden).step_by(BLOCK) {
            let n = BLOCK.min(hidden - start);
            let z = &mut z[..n];
            z.copy_from_slice(&self.biases[start..start + n]);
            for (vi, w) in v.iter().zip(&self.input_weights) {
                for (zj, wj) in z.iter_mut().zip(&w[start..start + n]) {
                    *zj += vi * wj;
                }
            }
            match self.activation {
                ElmActivation::Tanh => z.iter_mut().for_each(|zj| *zj = tanh(*zj)),
                ElmActivation::Relu => z.iter_mut().for_each(|zj| *zj = zj.max(0.0)),
            }
            for (acc, b) in partial.iter_mut().zip(&self.output_weights) {
                for ((a, h), bj) in acc.iter_mut().zip(z.iter()).zip(&b[start..start + n]) {
                    *a += h * bj;
                }
            }
        }
        let mut y = self.offset;
        for (yk, acc) in y.iter_mut().zip(&partial) {
            *yk += acc.iter().sum::<f64>();
        }
        y
    }

    /// The base displacement (m) the policy commands with the base at `effector_m` and the tip
    /// `error_m` short of its target, both in m (the network works in mm).
    pub fn command_m(
        &self,
        effector_m: &Vector3<f64>,
        error_m: &Vector3<f64>,
    ) -> Result<Vector3<f64>> {
        let x = [
            effector_m.x * 1e3,
            effector_m.y * 1e3,
            effector_m.z * 1e3,
            error_m.x * 1e3,
            error_m.y * 1e3,
            error_m.z * 1e3,
        ];
        let y = self.predict(&x)?;
        Ok(Vector3::new(y[0], y[1], y[2]) * 1e-3)
    }
}

/// `exp(x)` for `x <= 0` without branches, so that a loop over neurons vectorises (libm's `tanh` costs
/// about 30 ns a call here, most of a network's evaluation). Cody-Waite reduction `x = k ln 2 + r`,
/// `|r| <= ln 2 / 2`, the degree-13 Taylor polynomial of `exp(r)` (truncation below 1e-17 relative,
/// evaluated by Estrin's scheme) and `2^k` written into the exponent bits; within 5e-16 of
/// `f64::exp` (test below). Below -708 the result is `exp(-708)`, which callers treat as 0.
#[inline(always)]
fn exp_non_positive(x: f64) -> f64 {
    const LOG2_E: f64 = std::f64::consts::LOG2_E;
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // Adding 1.5 * 2^52 rounds to an integer, held in the low bits of the sum's mantissa.
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let x = x.max(-708.0);
    let shifted = x * LOG2_E + ROUND;
    let k = shifted - ROUND;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // Taylor polynomial on 1/n!, n = 0..=13, by Estrin's scheme: pairs, then powers r^2, r^4, r^8, so
    // the evaluation is four multiply-add levels deep instead of thirteen.
    const C: [f64; 14] = [
        1.0,
        1.0,
        0.5,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5_040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let pair = |i: usize| C[i] + C[i + 1] * r;
    let low = (pair(0) + pair(2) * r2) + (pair(4) + pair(6) * r2) * r4;
    let high = (pair(8) + pair(10) * r2) + pair(12) * r4;
    let p = low + high * r8;
    let k_int = shifted.to_bits() as i64 - ROUND.to_bits() as i64;
    p * f64::from_bits(((k_int + 1023) << 52) as u64)
}

/// `tanh(z) = sign(z) (1 - t) / (1 + t)`, `t = exp(-2 |z|)`: absolute error below 1e-15 (a
/// network sums the activations, so the absolute error is what reaches its output).
#[inline(always)]
fn tanh(z: f64) -> f64 {
    let t = exp_non_positive(-2.0 * z.abs());
    ((1.0 - t) / (1.0 + t)).copysign(z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn branch_free_exp_and_tanh_match_libm() {
        let mut worst_exp: f64 = 0.0;
        let mut worst_tanh: f64 = 0.0;
        for i in 0..=200_000 {
            let x = -750.0 * (i as f64 / 200_000.0).powi(3);
            if x > -708.0 {
                worst_exp = worst_exp.max((exp_non_positive(x) / x.exp() - 1.0).abs());
            }
            let z = 40.0 * (i as f64 / 100_000.0 - 1.0);
            worst_tanh = worst_tanh.max((tanh(z) - z.tanh()).abs());
        }
        assert!(worst_exp < 5e-16, "exp relative error {worst_exp:e}");
        assert!(worst_tanh < 1e-15, "tanh absolute error {worst_tanh:e}");
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(800.0), 1.0);
        assert_eq!(tanh(-800.0), -1.0);
    }

    /// A network of `hidden` neurons with reproducible weights, and the same evaluated naively.
    fn network(
        hidden: usize,
        activation: ElmActivation,
    ) -> (ElmPolicy, impl Fn(&[f64; 6]) -> [f64; 3]) {
        let value = |i: usize| ((i as f64 * 0.618_033_988_75).fract() - 0.5) * 0.8;
        let w: Vec<f64> = (0..ELM_INPUTS * hidden).map(value).collect();
        let b: Vec<f64> = (0..hidden).map(|j| value(j + 7_000)).collect();
        let out: Vec<f64> = (0..hidden * ELM_OUTPUTS)
            .map(|i| value(i + 9_000))
            .collect();
        let (lo, hi) = ([-5.0; ELM_INPUTS], [5.0; ELM_INPUTS]);
        let policy = ElmPolicy::new(
            &w,
            &b,
            &out,
            &[0.1, -0.2, 0.3],
            Some((&lo, &hi)),
            activation,
        )
        .unwrap();
        let naive = move |x: &[f64; 6]| {
            let mut y = [0.1, -0.2, 0.3];
            for j in 0..hidden {
                let z = b[j]
                    + (0..6)
                        .map(|i| x[i].clamp(-5.0, 5.0) * w[i * hidden + j])
                        .sum::<f64>();
                let h = match activation {
                    ElmActivation::Tanh => z.tanh(),
                    ElmActivation::Relu => z.max(0.0),
                };
                for k in 0..3 {
                    y[k] += h * out[j * 3 + k];
                }
            }
            y
        };
        (policy, naive)
    }

    #[test]
    fn the_policy_is_the_folded_network_with_clipped_inputs() {
        // 130 neurons: two full blocks and a partial one.
        for activation in [ElmActivation::Tanh, ElmActivation::Relu] {
            let (policy, naive) = network(130, activation);
            assert_eq!(policy.hidden(), 130);
            for x in [
                [0.0; 6],
                [1.0, -2.0, 3.0, 0.5, -0.25, 4.0],
                [9.0, -7.0, 0.0, 60.0, -1.0, 2.0],
            ] {
                let (got, want) = (policy.predict(&x).unwrap(), naive(&x));
                for k in 0..3 {
                    assert!(
                        (got[k] - want[k]).abs() < 1e-13,
                        "{activation:?} {x:?}: {got:?} vs {want:?}"
                    );
                }
            }
            // Beyond the clip bounds the output no longer changes.
            let far = policy.predict(&[50.0, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
            assert_eq!(
                far,
                policy.predict(&[5.0, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap()
            );
        }
        let (policy, _) = network(3, ElmActivation::Tanh);
        let m = policy
            .command_m(
                &Vector3::new(1e-3, 2e-3, 3e-3),
                &Vector3::new(0.0, -1e-4, 2e-4),
            )
            .unwrap();
        let y = policy.predict(&[1.0, 2.0, 3.0, 0.0, -0.1, 0.2]).unwrap();
        assert!((m - Vector3::new(y[0], y[1], y[2]) * 1e-3).norm() < 1e-18);
    }

    #[test]
    fn bad_arrays_and_inputs_are_named() {
        let message = |r: Result<ElmPolicy>| r.unwrap_err().to_string();
        let ok_w = vec![0.0; 12];
        let e = message(ElmPolicy::new(
            &ok_w[..11],
            &[0.0; 2],
            &[0.0; 6],
            &[0.0; 3],
            None,
            ElmActivation::Tanh,
        ));
        assert!(
            e.contains("input_weights") && e.contains("12 values for 2 hidden neurons"),
            "{e}"
        );
        let e = message(ElmPolicy::new(
            &ok_w,
            &[0.0; 2],
            &[0.0; 5],
            &[0.0; 3],
            None,
            ElmActivation::Tanh,
        ));
        assert!(e.contains("output_weights"), "{e}");
        let e = message(ElmPolicy::new(
            &[],
            &[],
            &[],
            &[0.0; 3],
            None,
            ElmActivation::Tanh,
        ));
        assert!(e.contains("at least one hidden neuron"), "{e}");
        let mut nan_w = ok_w.clone();
        nan_w[5] = f64::NAN;
        let e = message(ElmPolicy::new(
            &nan_w,
            &[0.0; 2],
            &[0.0; 6],
            &[0.0; 3],
            None,
            ElmActivation::Tanh,
        ));
        assert!(
            e.contains("input_weights") && e.contains("index 5") && e.contains("finite"),
            "{e}"
        );
        let (lo, hi) = ([0.0; 6], [1.0, 1.0, -1.0, 1.0, 1.0, 1.0]);
        let e = message(ElmPolicy::new(
            &ok_w,
            &[0.0; 2],
            &[0.0; 6],
            &[0.0; 3],
            Some((&lo, &hi)),
            ElmActivation::Relu,
        ));
        assert!(e.contains("input 2"), "{e}");
        let (policy, _) = network(4, ElmActivation::Tanh);
        let e = policy
            .predict(&[0.0, f64::INFINITY, 0.0, 0.0, 0.0, 0.0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("ELM input") && e.contains("index 1"), "{e}");
    }
}
