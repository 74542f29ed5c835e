//! The foam the tissue tests are set on: a 30 kPa, nu 0.45, 40 kg/m^3 polyurethane phantom (the
//! packaged `thin-needle` scene's material); their tolerances were chosen on it.

use needlers_core::tissue::Material;

/// The tests' reference foam (SI units).
pub const TEST_FOAM: Material = Material {
    young_pa: 30e3,
    poisson: 0.45,
    density_kg_m3: 40.0,
};
