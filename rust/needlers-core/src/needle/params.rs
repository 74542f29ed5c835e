//! Needle material, geometry and discretisation parameters, and the circular cross-section.

use serde::{Deserialize, Serialize};

use crate::error::{NeedlersError, Result};

/// Cross-section properties of a solid or hollow circular rod.
///
/// All quantities are SI: areas in m^2, second moments in m^4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Outer radius `r` (m).
    pub radius_m: f64,
    /// Inner radius `r_i` (m); 0 for a solid rod.
    pub inner_radius_m: f64,
    /// Area `A = pi (r^2 - r_i^2)` (m^2).
    pub area_m2: f64,
    /// Bending second moment `I_y = I_z = pi (r^4 - r_i^4) / 4` (m^4).
    pub inertia_m4: f64,
    /// Torsion constant `J = 2 I` (m^4), exact for circular sections.
    pub polar_m4: f64,
    /// Timoshenko shear coefficient `kappa` (dimensionless).
    pub shear_coefficient: f64,
    /// Shear area `A_s = kappa A` (m^2).
    pub shear_area_m2: f64,
}

impl Section {
    /// Circular section of outer radius `radius_m` and inner radius `inner_radius_m` (0 = solid).
    ///
    /// The shear coefficient is Cowper's (1966) formula for a circular tube with `m = r_i / r`:
    ///
    /// `kappa = 6 (1 + nu) (1 + m^2)^2 / ((7 + 6 nu) (1 + m^2)^2 + (20 + 12 nu) m^2)`,
    ///
    /// which is `6 (1 + nu) / (7 + 6 nu)` for a solid circle (`m = 0`, ~0.886 at `nu = 0.3`) and
    /// tends to the thin-walled tube value `2 (1 + nu) / (4 + 3 nu)` as `m -> 1`.
    pub fn circular(radius_m: f64, inner_radius_m: f64, poisson: f64) -> Result<Self> {
        check_positive("radius_m", radius_m)?;
        if !inner_radius_m.is_finite() || inner_radius_m < 0.0 || inner_radius_m >= radius_m {
            return Err(NeedlersError::invalid(
                "inner_radius_m",
                inner_radius_m,
                &format!("finite value in [0, radius_m = {radius_m}) m"),
            ));
        }
        check_poisson(poisson)?;
        let (r2, ri2) = (radius_m * radius_m, inner_radius_m * inner_radius_m);
        let area_m2 = std::f64::consts::PI * (r2 - ri2);
        let inertia_m4 = std::f64::consts::PI * (r2 * r2 - ri2 * ri2) / 4.0;
        let m2 = ri2 / r2;
        let p = (1.0 + m2) * (1.0 + m2);
        let shear_coefficient =
            6.0 * (1.0 + poisson) * p / ((7.0 + 6.0 * poisson) * p + (20.0 + 12.0 * poisson) * m2);
        Ok(Self {
            radius_m,
            inner_radius_m,
            area_m2,
            inertia_m4,
            polar_m4: 2.0 * inertia_m4,
            shear_coefficient,
            shear_area_m2: shear_coefficient * area_m2,
        })
    }
}

/// Parameters of the needle model.
///
/// Defaults (see [`NeedleParams::default`]): solid steel rod, 180 mm long, radius 0.5 mm,
/// E = 200 GPa, nu = 0.3, 7850 kg/m^3, 36 elements, Rayleigh damping 0.1 / 0.1. It is also the
/// scene file's `[needle]` section ([`crate::scene::NeedleConfig`]), whose defaults are those of
/// the built-in scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NeedleParams {
    /// Needle length from base to tip (m). Default 0.18.
    pub length_m: f64,
    /// Outer radius (m). Default 0.5e-3.
    pub radius_m: f64,
    /// Inner radius (m); 0 for a solid needle. Default 0.
    pub inner_radius_m: f64,
    /// Young's modulus `E` (Pa). Default 200e9.
    pub young_pa: f64,
    /// Poisson's ratio `nu`, in (-1, 0.5). Default 0.3.
    pub poisson: f64,
    /// Mass density (kg/m^3). Default 7850.
    pub density_kg_m3: f64,
    /// Number of beam elements (>= 1); the needle has `elements + 1` nodes. Default 36.
    pub elements: usize,
    /// Rayleigh mass coefficient `r_M` (1/s), `C = r_M M + r_K K`. Default 0.1.
    pub rayleigh_mass: f64,
    /// Rayleigh stiffness coefficient `r_K` (s). Default 0.1.
    pub rayleigh_stiffness: f64,
}

impl Default for NeedleParams {
    fn default() -> Self {
        Self {
            length_m: 0.18,
            radius_m: 0.5e-3,
            inner_radius_m: 0.0,
            young_pa: 200e9,
            poisson: 0.3,
            density_kg_m3: 7850.0,
            elements: 36,
            rayleigh_mass: 0.1,
            rayleigh_stiffness: 0.1,
        }
    }
}

/// Largest number of beam elements of a needle: 0.01 mm elements on a 100 mm needle, far finer than
/// any tissue mesh it meets; larger requests are refused before anything is allocated.
pub const MAX_NEEDLE_ELEMENTS: usize = 10_000;

impl NeedleParams {
    /// Check every parameter; the error names the first offending one, its value and the range.
    pub fn validate(&self) -> Result<()> {
        check_positive("length_m", self.length_m)?;
        check_positive("young_pa", self.young_pa)?;
        check_positive("density_kg_m3", self.density_kg_m3)?;
        if self.elements == 0 || self.elements > MAX_NEEDLE_ELEMENTS {
            return Err(NeedlersError::invalid(
                "elements",
                self.elements,
                &format!("an integer in [1, {MAX_NEEDLE_ELEMENTS}]"),
            ));
        }
        check_non_negative("rayleigh_mass", self.rayleigh_mass)?;
        check_non_negative("rayleigh_stiffness", self.rayleigh_stiffness)?;
        Section::circular(self.radius_m, self.inner_radius_m, self.poisson).map(|_| ())
    }

    /// The cross-section these parameters describe (validates the radii and `nu`).
    pub fn section(&self) -> Result<Section> {
        Section::circular(self.radius_m, self.inner_radius_m, self.poisson)
    }

    /// Shear modulus `G = E / (2 (1 + nu))` (Pa).
    pub fn shear_modulus_pa(&self) -> f64 {
        self.young_pa / (2.0 * (1.0 + self.poisson))
    }

    /// Rest length of one element, `length_m / elements` (m).
    pub fn element_length_m(&self) -> f64 {
        self.length_m / self.elements as f64
    }
}

fn check_positive(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(NeedlersError::invalid(name, v, "finite value > 0"))
    }
}

fn check_non_negative(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(NeedlersError::invalid(name, v, "finite value >= 0"))
    }
}

fn check_poisson(nu: f64) -> Result<()> {
    if nu.is_finite() && nu > -1.0 && nu < 0.5 {
        Ok(())
    } else {
        Err(NeedlersError::invalid(
            "poisson",
            nu,
            "finite value in the open interval (-1, 0.5)",
        ))
    }
}
