//! A seeded xorshift generator shared by the randomised tests (reproducible, no dependency).

#![allow(dead_code)]

use nalgebra::Vector3;

/// Seeded xorshift generator.
pub struct Rng(pub u64);

impl Rng {
    /// A uniform sample in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A uniform sample in [-1, 1).
    pub fn next(&mut self) -> f64 {
        2.0 * self.unit() - 1.0
    }

    /// A vector of three samples in [-1, 1).
    pub fn vector(&mut self) -> Vector3<f64> {
        Vector3::new(self.next(), self.next(), self.next())
    }
}
