//! `[tissue.motion]`: a prescribed rigid motion of the foam's fixed faces (the container moving,
//! as a breathing patient moves an organ), a sine or a recorded trajectory.
//!
//! Both give the faces' displacement from their rest place as `d(t) = p(t) - p(0)`, so an
//! insertion starts with the foam at rest where it was meshed; `t` is the insertion's time (s).

use std::path::Path;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::error::ConfigError;

/// The header a recorded trajectory's CSV file must start with.
pub const RECORDING_HEADER: [&str; 4] = ["t_s", "x_m", "y_m", "z_m"];

/// `[tissue.motion]` as written in the scene file; `kind` selects the variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TissueMotionConfig {
    /// `p(t) = amplitude_m * sin(2 pi frequency_hz t + phase_rad)`, per axis.
    Sine {
        /// Amplitude along x, y, z (m).
        amplitude_m: [f64; 3],
        /// Frequency (Hz), `> 0`.
        frequency_hz: f64,
        /// Phase at `t = 0` (rad).
        phase_rad: f64,
    },
    /// `p(t)` interpolated linearly in a CSV file of `t_s, x_m, y_m, z_m` rows (`t_s` from 0,
    /// increasing); held at the last row after its time.
    Recorded {
        /// Path of the CSV file (relative paths from the working directory).
        recording_csv: String,
    },
}

/// The evaluated motion: what [`TissueMotionConfig::support_motion`] builds.
#[derive(Debug, Clone, PartialEq)]
pub enum SupportMotion {
    /// See [`TissueMotionConfig::Sine`].
    Sine {
        /// Amplitude along x, y, z (m).
        amplitude_m: Vector3<f64>,
        /// Angular frequency `2 pi f` (rad/s).
        omega_rad_s: f64,
        /// Phase (rad).
        phase_rad: f64,
    },
    /// Samples `(t_s, p)` with strictly increasing times, the first at 0 s.
    Recorded {
        /// Sample times (s).
        times_s: Vec<f64>,
        /// Positions (m), one per sample.
        positions_m: Vec<Vector3<f64>>,
    },
}

impl SupportMotion {
    /// `p(t)` (m) before the offset `p(0)` is taken out.
    fn position_m(&self, t_s: f64) -> Vector3<f64> {
        match self {
            SupportMotion::Sine {
                amplitude_m,
                omega_rad_s,
                phase_rad,
            } => amplitude_m * (omega_rad_s * t_s + phase_rad).sin(),
            SupportMotion::Recorded {
                times_s,
                positions_m,
            } => {
                let last = times_s.len() - 1;
                if t_s >= times_s[last] {
                    return positions_m[last];
                }
                // First sample after t (t >= 0 = times_s[0], so k >= 1).
                let k = times_s.partition_point(|&s| s <= t_s).max(1);
                let a = (t_s - times_s[k - 1]) / (times_s[k] - times_s[k - 1]);
                positions_m[k - 1] * (1.0 - a) + positions_m[k] * a
            }
        }
    }

    /// Displacement of the fixed faces from their rest place at time `t_s` (m): `p(t) - p(0)`.
    pub fn displacement_m(&self, t_s: f64) -> Vector3<f64> {
        self.position_m(t_s.max(0.0)) - self.position_m(0.0)
    }
}

fn out_of_range(key: &str, value: impl std::fmt::Display, expected: &str) -> ConfigError {
    ConfigError::OutOfRange {
        key: key.to_string(),
        value: value.to_string(),
        expected: expected.to_string(),
    }
}

impl TissueMotionConfig {
    /// Checks the values (and, for a recording, reads and checks its file) and builds the motion.
    /// Errors name the full key, and for a recording the file and line.
    pub fn support_motion(&self) -> Result<SupportMotion, ConfigError> {
        match self {
            TissueMotionConfig::Sine {
                amplitude_m,
                frequency_hz,
                phase_rad,
            } => {
                for (axis, a) in amplitude_m.iter().enumerate() {
                    if !a.is_finite() {
                        return Err(out_of_range(
                            &format!("tissue.motion.amplitude_m[{axis}]"),
                            a,
                            "a finite amplitude (m)",
                        ));
                    }
                }
                if !(frequency_hz.is_finite() && *frequency_hz > 0.0) {
                    return Err(out_of_range(
                        "tissue.motion.frequency_hz",
                        frequency_hz,
                        "a finite frequency > 0 (Hz)",
                    ));
                }
                if !phase_rad.is_finite() {
                    return Err(out_of_range(
                        "tissue.motion.phase_rad",
                        phase_rad,
                        "a finite phase (rad)",
                    ));
                }
                Ok(SupportMotion::Sine {
                    amplitude_m: Vector3::from(*amplitude_m),
                    omega_rad_s: 2.0 * std::f64::consts::PI * frequency_hz,
                    phase_rad: *phase_rad,
                })
            }
            TissueMotionConfig::Recorded { recording_csv } => read_recording(recording_csv),
        }
    }
}

/// Reads a recorded trajectory: header [`RECORDING_HEADER`], then at least two rows of finite
/// numbers with times strictly increasing from 0 s.
fn read_recording(path: &str) -> Result<SupportMotion, ConfigError> {
    const KEY: &str = "tissue.motion.recording_csv";
    let text = std::fs::read_to_string(Path::new(path)).map_err(|e| {
        out_of_range(
            KEY,
            format!("{path:?}"),
            &format!("a readable CSV file ({e})"),
        )
    })?;
    let bad = |line: usize, what: String| {
        out_of_range(KEY, format!("{path:?}"), &format!("line {line}: {what}"))
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let header: Vec<&str> = lines
        .next()
        .map(|(_, l)| l.split(',').map(str::trim).collect())
        .unwrap_or_default();
    if header != RECORDING_HEADER {
        return Err(bad(
            1,
            format!(
                "the header {}, found {:?}",
                RECORDING_HEADER.join(","),
                header.join(",")
            ),
        ));
    }
    let (mut times_s, mut positions_m) = (Vec::new(), Vec::new());
    for (line, row) in lines {
        let values: Vec<f64> = row
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| bad(line, format!("four numbers, found {row:?} ({e})")))?;
        if values.len() != 4 || !values.iter().all(|v| v.is_finite()) {
            return Err(bad(line, format!("four finite numbers, found {row:?}")));
        }
        let t = values[0];
        if times_s.is_empty() && t != 0.0 {
            return Err(bad(line, format!("the first time t_s = 0, found {t}")));
        }
        if let Some(&previous) = times_s.last() {
            if t <= previous {
                return Err(bad(
                    line,
                    format!("times increasing, found {t} after {previous}"),
                ));
            }
        }
        times_s.push(t);
        positions_m.push(Vector3::new(values[1], values[2], values[3]));
    }
    if times_s.len() < 2 {
        return Err(out_of_range(
            KEY,
            format!("{path:?}"),
            &format!(
                "at least two rows after the header, found {}",
                times_s.len()
            ),
        ));
    }
    Ok(SupportMotion::Recorded {
        times_s,
        positions_m,
    })
}
