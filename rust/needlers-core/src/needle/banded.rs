//! Symmetric banded matrices and their in-place Cholesky factorisation.
//!
//! The needle's free system (6 DOF per free node, beam elements coupling neighbours only) has a
//! half-bandwidth of 11, so a banded Cholesky costs `O(n b^2)` and the solve `O(n b)`.

use crate::error::{NeedlersError, Result};

/// Symmetric `n x n` matrix with half-bandwidth `bw`, lower band stored row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct BandedSym {
    n: usize,
    bw: usize,
    /// `data[i * (bw + 1) + (bw - (i - j))] = A[i][j]` for `i - bw <= j <= i`.
    data: Vec<f64>,
    factored: bool,
}

impl BandedSym {
    /// Zero matrix of size `n` and half-bandwidth `bw`.
    pub fn zeros(n: usize, bw: usize) -> Self {
        Self {
            n,
            bw,
            data: vec![0.0; n * (bw + 1)],
            factored: false,
        }
    }

    /// Matrix size.
    pub fn size(&self) -> usize {
        self.n
    }

    /// Whether the storage currently holds a Cholesky factor.
    pub fn is_factored(&self) -> bool {
        self.factored
    }

    /// Reset every entry to zero (keeps the allocation).
    pub fn fill_zero(&mut self) {
        self.data.iter_mut().for_each(|v| *v = 0.0);
        self.factored = false;
    }

    #[inline]
    fn idx(&self, i: usize, j: usize) -> usize {
        i * (self.bw + 1) + self.bw + j - i
    }

    /// `A[i][j]` (symmetric access); zero outside the band.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        if i - j > self.bw {
            0.0
        } else {
            self.data[self.idx(i, j)]
        }
    }

    /// Add `v` to `A[i][j]` (and, by symmetry, `A[j][i]`). Entries outside the band are an
    /// assembly bug and are reported as a solver error.
    pub fn add(&mut self, i: usize, j: usize, v: f64) -> Result<()> {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        if i - j > self.bw || i >= self.n {
            return Err(NeedlersError::Solver(format!(
                "entry ({i}, {j}) outside the band (size {}, half-bandwidth {})",
                self.n, self.bw
            )));
        }
        let k = self.idx(i, j);
        self.data[k] += v;
        Ok(())
    }

    /// `self = alpha * a + beta * b` entrywise (same shape required).
    pub fn set_combination(&mut self, alpha: f64, a: &Self, beta: f64, b: &Self) {
        for ((d, x), y) in self.data.iter_mut().zip(&a.data).zip(&b.data) {
            *d = alpha * x + beta * y;
        }
        self.factored = false;
    }

    /// `y = A x` for the (unfactored) symmetric matrix.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        let bw = self.bw;
        y.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..self.n {
            let j0 = i.saturating_sub(bw);
            let row = &self.data[i * (bw + 1)..(i + 1) * (bw + 1)];
            for j in j0..i {
                let a = row[bw + j - i];
                y[i] += a * x[j];
                y[j] += a * x[i];
            }
            y[i] += row[bw] * x[i];
        }
    }

    /// In-place Cholesky `A = L L^T`. Errors if a pivot is not positive (matrix not SPD).
    pub fn factorize(&mut self) -> Result<()> {
        let bw = self.bw;
        for i in 0..self.n {
            let j0 = i.saturating_sub(bw);
            for j in j0..=i {
                let k0 = j0.max(j.saturating_sub(bw));
                let mut sum = self.data[self.idx(i, j)];
                for k in k0..j {
                    sum -= self.data[self.idx(i, k)] * self.data[self.idx(j, k)];
                }
                if i == j {
                    if !(sum.is_finite() && sum > 0.0) {
                        self.factored = false;
                        return Err(NeedlersError::Solver(format!(
                            "banded Cholesky: pivot {i} is {sum} (matrix not positive definite)"
                        )));
                    }
                    let k = self.idx(i, i);
                    self.data[k] = sum.sqrt();
                } else {
                    let k = self.idx(i, j);
                    self.data[k] = sum / self.data[self.idx(j, j)];
                }
            }
        }
        self.factored = true;
        Ok(())
    }

    /// Solve `A x = b` in place with the stored factor (`x` holds `b` on entry).
    pub fn solve_in_place(&self, x: &mut [f64]) -> Result<()> {
        if !self.factored {
            return Err(NeedlersError::Solver(
                "banded solve requested before a successful factorisation".into(),
            ));
        }
        if x.len() != self.n {
            return Err(NeedlersError::invalid(
                "rhs",
                format!("length {}", x.len()),
                &format!("length {}", self.n),
            ));
        }
        let bw = self.bw;
        // Leading zeros of the right-hand side stay zero in the forward pass (constraint rows
        // on the needle's tip end start late), so it starts at the first non-zero.
        let first = x.iter().position(|&v| v != 0.0).unwrap_or(self.n);
        for i in first..self.n {
            let lo = i.saturating_sub(bw).max(first);
            let row = &self.data[self.idx(i, lo)..self.idx(i, i)];
            let mut s = x[i];
            for (a, xk) in row.iter().zip(&x[lo..i]) {
                s -= a * xk;
            }
            x[i] = s / self.data[self.idx(i, i)];
        }
        for i in (0..self.n).rev() {
            let mut s = x[i];
            for k in i + 1..(i + bw + 1).min(self.n) {
                s -= self.data[self.idx(k, i)] * x[k];
            }
            x[i] = s / self.data[self.idx(i, i)];
        }
        Ok(())
    }

    /// Solves `A X = B` in place for `m` right-hand sides stored row-major (`x[i * m + c]` is
    /// row `i` of column `c`). Each column sees exactly the operations of
    /// [`BandedSym::solve_in_place`], in the same order (so the results are identical), but the
    /// inner loops run over the columns, contiguous in memory.
    pub fn solve_rows_in_place(&self, x: &mut [f64], m: usize) -> Result<()> {
        if !self.factored {
            return Err(NeedlersError::Solver(
                "banded solve requested before a successful factorisation".into(),
            ));
        }
        if x.len() != self.n * m {
            return Err(NeedlersError::invalid(
                "rhs",
                format!("length {}", x.len()),
                &format!("length {} (size x columns)", self.n * m),
            ));
        }
        if m == 0 {
            return Ok(());
        }
        let bw = self.bw;
        for i in 0..self.n {
            let (done, rest) = x.split_at_mut(i * m);
            let xi = &mut rest[..m];
            for k in i.saturating_sub(bw)..i {
                let a = self.data[self.idx(i, k)];
                for (v, xk) in xi.iter_mut().zip(&done[k * m..(k + 1) * m]) {
                    *v -= a * xk;
                }
            }
            let d = self.data[self.idx(i, i)];
            xi.iter_mut().for_each(|v| *v /= d);
        }
        for i in (0..self.n).rev() {
            let (head, later) = x.split_at_mut((i + 1) * m);
            let xi = &mut head[i * m..];
            for k in i + 1..(i + bw + 1).min(self.n) {
                let a = self.data[self.idx(k, i)];
                let off = (k - i - 1) * m;
                for (v, xk) in xi.iter_mut().zip(&later[off..off + m]) {
                    *v -= a * xk;
                }
            }
            let d = self.data[self.idx(i, i)];
            xi.iter_mut().for_each(|v| *v /= d);
        }
        Ok(())
    }
}
