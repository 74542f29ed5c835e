//! Isotropic linear-elastic material and Rayleigh damping coefficients.

use nalgebra::SMatrix;

use crate::error::{NeedlersError, Result};

/// Isotropic linear-elastic material of the tissue (a scene's `[tissue]` values).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus `E` (Pa), finite and > 0.
    pub young_pa: f64,
    /// Poisson's ratio `nu` (dimensionless), in `(-1, 0.5)`.
    pub poisson: f64,
    /// Mass density `rho` (kg/m^3), finite and > 0.
    pub density_kg_m3: f64,
}

impl Material {
    /// Checks the ranges documented on the fields.
    pub fn validate(&self) -> Result<()> {
        if !(self.young_pa.is_finite() && self.young_pa > 0.0) {
            return Err(NeedlersError::invalid(
                "young_pa",
                self.young_pa,
                "a finite Young's modulus > 0 (Pa)",
            ));
        }
        if !(self.poisson > -1.0 && self.poisson < 0.5) {
            return Err(NeedlersError::invalid(
                "poisson",
                self.poisson,
                "a Poisson's ratio in (-1, 0.5)",
            ));
        }
        if !(self.density_kg_m3.is_finite() && self.density_kg_m3 > 0.0) {
            return Err(NeedlersError::invalid(
                "density_kg_m3",
                self.density_kg_m3,
                "a finite density > 0 (kg/m^3)",
            ));
        }
        Ok(())
    }

    /// Lamé parameters `(lambda, mu)` (Pa).
    pub fn lame(&self) -> (f64, f64) {
        let (e, nu) = (self.young_pa, self.poisson);
        (
            e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
            e / (2.0 * (1.0 + nu)),
        )
    }

    /// The 6x6 isotropic elasticity matrix `D` (Pa) in Voigt order `(xx, yy, zz, yz, xz, xy)` with
    /// engineering shear strains.
    pub fn elasticity_matrix(&self) -> SMatrix<f64, 6, 6> {
        let (lambda, mu) = self.lame();
        let mut d = SMatrix::<f64, 6, 6>::zeros();
        for i in 0..3 {
            for j in 0..3 {
                d[(i, j)] = if i == j { lambda + 2.0 * mu } else { lambda };
            }
            d[(i + 3, i + 3)] = mu;
        }
        d
    }
}

/// Rayleigh damping `C = r_M M + r_K K` (SOFA convention: `K` is the stiffness).
///
/// Default: no damping (SOFA's default; the ICube needle scenes use 0.1 / 0.1).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Rayleigh {
    /// Mass-proportional coefficient `r_M` (1/s), finite and >= 0.
    pub mass: f64,
    /// Stiffness-proportional coefficient `r_K` (s), finite and >= 0.
    pub stiffness: f64,
}

impl Rayleigh {
    /// Checks that both coefficients are finite and non-negative.
    pub fn validate(&self) -> Result<()> {
        for (name, value) in [
            ("rayleigh.mass", self.mass),
            ("rayleigh.stiffness", self.stiffness),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(NeedlersError::invalid(
                    name,
                    value,
                    "a finite coefficient >= 0",
                ));
            }
        }
        Ok(())
    }
}
