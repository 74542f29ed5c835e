//! The per-block constraint laws and their parameter checks.

use crate::error::{NeedlersError, Result};

/// The law one block of constraint rows obeys, relating its violations `delta` (m) to its forces
/// `lambda` (N) in `delta = delta_free + W lambda`.
///
/// Sign convention: a positive `lambda` pushes its own `delta` towards positive values (`W` is
/// positive semi-definite), so a force that *opposes* a motion has the opposite sign to `delta`.
///
/// Three-row blocks order their rows as (normal or axial, lateral 1, lateral 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// One row held exactly: `delta = 0`, `lambda` of either sign.
    Bilateral,
    /// One row of frictionless contact: `0 <= delta` complementary to `lambda >= 0`.
    Unilateral,
    /// One row held while the force stays below a threshold, sliding at the threshold otherwise:
    /// either `delta = 0` and `|lambda| <= limit`, or `|lambda| = limit` with
    /// `lambda = -limit sign(delta)` (the force opposes the slide).
    ///
    /// Used for the cutting row at the needle tip (held until the cutting force) and for shaft
    /// stick/slip friction with a fixed grip force.
    ThresholdSlide {
        /// Force threshold (N), `>= 0`.
        limit: f64,
    },
    /// Three rows of Coulomb friction: row 0 is a [`Law::Unilateral`] normal; rows 1-2 are
    /// tangential with `|lambda_t| <= mu lambda_n`, sticking (`delta_t = 0`) inside the cone and
    /// slipping on its boundary with `lambda_t` anti-parallel to `delta_t`.
    CoulombFriction {
        /// Friction coefficient (dimensionless), `>= 0`.
        mu: f64,
    },
    /// Three rows of a needle guide: row 0 (axial) is a [`Law::ThresholdSlide`] with `limit`,
    /// rows 1-2 (lateral) are [`Law::Bilateral`]. This is the tip's cutting law and the shaft's
    /// friction law of the needle-tissue coupling.
    AxialThreshold {
        /// Axial force threshold (N), `>= 0`: the cutting force at the tip, the grip force on the
        /// shaft.
        limit: f64,
    },
    /// Three rows like [`Law::AxialThreshold`] with different thresholds per direction: the
    /// axial force stays in `[lower, upper]` (held inside, sliding at a bound). The needle tip
    /// uses it: advancing must overcome the cutting force (`lower = -cutting`), retracting
    /// only the friction (`upper = +friction`).
    AxialRange {
        /// Most negative axial force (N), `<= 0`.
        lower: f64,
        /// Most positive axial force (N), `>= 0`.
        upper: f64,
    },
}

impl Law {
    /// Number of constraint rows in a block of this law (1 or 3).
    pub const fn rows(&self) -> usize {
        match self {
            Law::Bilateral | Law::Unilateral | Law::ThresholdSlide { .. } => 1,
            Law::CoulombFriction { .. } | Law::AxialThreshold { .. } | Law::AxialRange { .. } => 3,
        }
    }

    /// Whether local row `row` (0-based within the block) is held exactly (`delta = 0`) by this
    /// law, so its residual counts towards the report's bilateral residual.
    pub const fn is_bilateral_row(&self, row: usize) -> bool {
        match self {
            Law::Bilateral => true,
            Law::AxialThreshold { .. } | Law::AxialRange { .. } => row > 0,
            _ => false,
        }
    }

    /// Checks the law's parameters; `block` is the block index used in the error message.
    pub fn validate(&self, block: usize) -> Result<()> {
        if let Law::AxialRange { lower, upper } = *self {
            if !(lower.is_finite() && lower <= 0.0) {
                return Err(NeedlersError::invalid(
                    &format!("laws[{block}] (AxialRange).lower"),
                    lower,
                    "a finite value <= 0",
                ));
            }
            if !(upper.is_finite() && upper >= 0.0) {
                return Err(NeedlersError::invalid(
                    &format!("laws[{block}] (AxialRange).upper"),
                    upper,
                    "a finite value >= 0",
                ));
            }
            return Ok(());
        }
        let (name, value, what) = match *self {
            Law::ThresholdSlide { limit } => ("limit", limit, "ThresholdSlide"),
            Law::AxialThreshold { limit } => ("limit", limit, "AxialThreshold"),
            Law::CoulombFriction { mu } => ("mu", mu, "CoulombFriction"),
            Law::Bilateral | Law::Unilateral | Law::AxialRange { .. } => return Ok(()),
        };
        if value.is_finite() && value >= 0.0 {
            Ok(())
        } else {
            Err(NeedlersError::invalid(
                &format!("laws[{block}] ({what}).{name}"),
                value,
                "a finite value >= 0",
            ))
        }
    }
}
