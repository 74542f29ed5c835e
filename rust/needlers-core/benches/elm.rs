//! The learned controller's network evaluated natively: one command (6 inputs, 3 outputs) at the
//! shipped model's size (800 neurons) and at the paper's (25), for both activations.
//!
//! Run: `cargo bench -p needlers-core --bench elm`. Prints the median, mean and q75 per command.

use std::time::Instant;

use needlers_core::control::{ElmActivation, ElmPolicy, ELM_INPUTS, ELM_OUTPUTS};

fn policy(hidden: usize, activation: ElmActivation) -> ElmPolicy {
    let value = |i: usize| ((i as f64 * 0.618_033_988_75).fract() - 0.5) * 0.8;
    let w: Vec<f64> = (0..ELM_INPUTS * hidden).map(value).collect();
    let b: Vec<f64> = (0..hidden).map(|j| value(j + 7_000)).collect();
    let out: Vec<f64> = (0..hidden * ELM_OUTPUTS)
        .map(|i| value(i + 9_000))
        .collect();
    let (lo, hi) = ([-30.0; ELM_INPUTS], [120.0; ELM_INPUTS]);
    ElmPolicy::new(&w, &b, &out, &[0.0; 3], Some((&lo, &hi)), activation).expect("valid network")
}

fn main() {
    for (hidden, activation) in [
        (800, ElmActivation::Tanh),
        (800, ElmActivation::Relu),
        (25, ElmActivation::Tanh),
    ] {
        let p = policy(hidden, activation);
        let inputs: Vec<[f64; 6]> = (0..2_000)
            .map(|i| {
                let t = i as f64 / 2_000.0;
                [
                    20.0 * t - 10.0,
                    5.0 - 10.0 * t,
                    110.0 * t,
                    0.3 * t,
                    -0.2 * t,
                    0.1,
                ]
            })
            .collect();
        let mut sink = 0.0;
        let mut samples_us: Vec<f64> = Vec::with_capacity(inputs.len() * 5);
        for round in 0..6 {
            for x in &inputs {
                let started = Instant::now();
                let y = p.predict(x).expect("finite input");
                let us = started.elapsed().as_secs_f64() * 1e6;
                sink += y[0];
                if round > 0 {
                    samples_us.push(us);
                }
            }
        }
        samples_us.sort_by(f64::total_cmp);
        let n = samples_us.len();
        let mean = samples_us.iter().sum::<f64>() / n as f64;
        println!(
            "{hidden} neurons, {activation:?}: median {:.2} us, q75 {:.2} us, mean {mean:.2} us per command ({n} commands; checksum {sink:.3})",
            samples_us[n / 2],
            samples_us[3 * n / 4],
        );
    }
}
