//! Per-element precomputation and the co-rotational force of one linear tetrahedron.

use nalgebra::{Matrix3, SMatrix, Vector3};

use super::material::Material;
use super::polar::polar_rotation;

/// Rest data of one linear tetrahedron.
///
/// With rest nodes `X_0..X_3`, the shape-function gradients `b_i` (1/m) are the rows of
/// `[X1-X0, X2-X0, X3-X0]^-1` (and `b_0 = -(b_1 + b_2 + b_3)`); the stiffness is
/// `K_e = V B^T D B` (N/m), stored as its sixteen 3x3 node blocks `K_ij`.
#[derive(Debug, Clone)]
pub struct TetElement {
    /// Global node indices.
    pub nodes: [usize; 4],
    /// Rest positions `X_i` (m).
    pub rest: [Vector3<f64>; 4],
    /// `[X1-X0, X2-X0, X3-X0]^-1` (1/m), maps current edge vectors to `F`.
    pub rest_edges_inv: Matrix3<f64>,
    /// Shape-function gradients `b_i` (1/m).
    pub gradients: [Vector3<f64>; 4],
    /// Rest volume `V_e` (m^3), > 0.
    pub volume: f64,
    /// Stiffness blocks `K_ij` (N/m): `stiffness[i][j]` couples node `i`'s force to node `j`'s
    /// displacement. Boxed: the step's element passes use the closed forms instead, and keeping
    /// these 1.2 kB out of line keeps the hot per-element data compact in cache.
    pub stiffness: Box<[[Matrix3<f64>; 4]; 4]>,
    /// Lamé parameters times the rest volume, `(lambda V, mu V)` (N m): for the isotropic
    /// material `K_ij = lambda V b_i b_j^T + mu V (b_j b_i^T + (b_i . b_j) I)`.
    pub lame_volume: (f64, f64),
}

impl TetElement {
    /// Precomputes an element from its node indices and rest positions (a positively oriented,
    /// non-degenerate tetrahedron, as guaranteed by [`crate::mesh::TetMesh`]). `None` when the rest
    /// edge matrix is singular.
    pub fn new(nodes: [usize; 4], rest: [Vector3<f64>; 4], material: &Material) -> Option<Self> {
        let edges =
            Matrix3::from_columns(&[rest[1] - rest[0], rest[2] - rest[0], rest[3] - rest[0]]);
        let volume = edges.determinant() / 6.0;
        let inv = edges.try_inverse()?;
        let mut gradients = [Vector3::zeros(); 4];
        for i in 0..3 {
            gradients[i + 1] = inv.row(i).transpose();
        }
        gradients[0] = -(gradients[1] + gradients[2] + gradients[3]);
        // Small-strain operator B (6x12), Voigt order (xx, yy, zz, yz, xz, xy), engineering shear.
        let mut b = SMatrix::<f64, 6, 12>::zeros();
        for (i, g) in gradients.iter().enumerate() {
            let c = 3 * i;
            b[(0, c)] = g.x;
            b[(1, c + 1)] = g.y;
            b[(2, c + 2)] = g.z;
            b[(3, c + 1)] = g.z;
            b[(3, c + 2)] = g.y;
            b[(4, c)] = g.z;
            b[(4, c + 2)] = g.x;
            b[(5, c)] = g.y;
            b[(5, c + 1)] = g.x;
        }
        let k = b.transpose() * material.elasticity_matrix() * b * volume;
        let mut stiffness = Box::new([[Matrix3::zeros(); 4]; 4]);
        for i in 0..4 {
            for j in 0..4 {
                stiffness[i][j] = k.fixed_view::<3, 3>(3 * i, 3 * j).into_owned();
            }
        }
        let (lambda, mu) = material.lame();
        Some(TetElement {
            nodes,
            rest,
            rest_edges_inv: inv,
            gradients,
            volume,
            stiffness,
            lame_volume: (lambda * volume, mu * volume),
        })
    }

    /// Deformation gradient `F = [x1-x0, x2-x0, x3-x0] [X1-X0, X2-X0, X3-X0]^-1` for node positions
    /// `x` (m, indexed by global node).
    pub fn deformation_gradient(&self, x: &[Vector3<f64>]) -> Matrix3<f64> {
        let p = self.nodes.map(|n| x[n]);
        Matrix3::from_columns(&[p[1] - p[0], p[2] - p[0], p[3] - p[0]]) * self.rest_edges_inv
    }

    /// Co-rotation of the element: the rotation of the polar decomposition of `F` (see
    /// [`polar_rotation`]); `None` for non-finite positions.
    pub fn rotation(&self, x: &[Vector3<f64>]) -> Option<Matrix3<f64>> {
        polar_rotation(&self.deformation_gradient(x))
    }

    /// As [`TetElement::rotation`], warm-started from `guess` (updated to the result); see
    /// [`super::polar::polar_rotation_near`].
    pub fn rotation_near(
        &self,
        x: &[Vector3<f64>],
        guess: &mut nalgebra::UnitQuaternion<f64>,
    ) -> Option<Matrix3<f64>> {
        super::polar::polar_rotation_near(&self.deformation_gradient(x), guess)
    }

    /// Rotated shape-function gradients `R b_i` (1/m).
    pub fn rotated_gradients(&self, r: &Matrix3<f64>) -> [Vector3<f64>; 4] {
        self.gradients.map(|b| r * b)
    }

    /// Block `(i, j)` of the rotated stiffness `R K_e R^T` (N/m) times `scale`, from the rotated
    /// gradients `g = R b` ([`TetElement::rotated_gradients`]): `scale (lambda V g_i g_j^T +
    /// mu V (g_j g_i^T + (g_i . g_j) I))`, the isotropic closed form of `R K_ij R^T` (about 20
    /// flops instead of two 3x3 products).
    #[inline]
    pub fn rotated_stiffness_block(
        &self,
        g: &[Vector3<f64>; 4],
        i: usize,
        j: usize,
        scale: f64,
    ) -> Matrix3<f64> {
        let (lv, mv) = (scale * self.lame_volume.0, scale * self.lame_volume.1);
        let (gi, gj) = (g[i], g[j]);
        let mut k = (lv * gi) * gj.transpose() + (mv * gj) * gi.transpose();
        let d = mv * gi.dot(&gj);
        for c in 0..3 {
            k[(c, c)] += d;
        }
        k
    }

    /// Adds the element's contribution `-R K_e (R^T (x_e + c v_e) - X_e)` (N) to `out` (indexed by
    /// global node).
    ///
    /// With `c = 0` this is the co-rotational internal force `f_e = -R K_e (R^T x_e - X_e)`; with
    /// `R = I` the linear one `-K_e (x_e - X_e)`. A non-zero `c` (s) folds the damping/stiffness
    /// term `-c R K_e R^T v_e` of the implicit step into the same pass.
    ///
    /// Computed through the stress of the isotropic material: with the local displacements
    /// `u_j = R^T (x_j + c v_j) - X_j` and their gradient `G = sum_j u_j b_j^T`,
    /// `sum_j K_ij u_j = V sigma b_i`, `sigma = lambda tr(G) I + mu (G + G^T)`.
    pub fn add_force(
        &self,
        r: &Matrix3<f64>,
        x: &[Vector3<f64>],
        c: f64,
        v: &[Vector3<f64>],
        out: &mut [Vector3<f64>],
    ) {
        let mut grad = Matrix3::zeros();
        for j in 0..4 {
            let n = self.nodes[j];
            let mut p = x[n];
            if c != 0.0 {
                p += c * v[n];
            }
            let u = r.tr_mul(&p) - self.rest[j];
            grad += u * self.gradients[j].transpose();
        }
        let (lv, mv) = self.lame_volume;
        let mut stress = (grad + grad.transpose()) * mv;
        let t = lv * grad.trace();
        for k in 0..3 {
            stress[(k, k)] += t;
        }
        // Rotated back: -R (V sigma) b_i = -(R V sigma) b_i.
        let rs = r * stress;
        for i in 0..4 {
            out[self.nodes[i]] -= rs * self.gradients[i];
        }
    }

    /// Adds `-R K_e R^T dx_e` (N) to `out`: the tangent `df_e/dx` (with `dR/dx` dropped, as SOFA)
    /// applied to the node displacements `dx` (m, indexed by global node).
    pub fn add_tangent_product(
        &self,
        r: &Matrix3<f64>,
        dx: &[Vector3<f64>],
        out: &mut [Vector3<f64>],
    ) {
        let local = self.nodes.map(|n| r.tr_mul(&dx[n]));
        for i in 0..4 {
            let mut f = Vector3::zeros();
            for j in 0..4 {
                f += self.stiffness[i][j] * local[j];
            }
            out[self.nodes[i]] -= r * f;
        }
    }

    /// Strain energy (J) of the co-rotational model, `1/2 u^T K_e u` with the local displacements
    /// `u_j = R^T x_j - X_j`: `V (mu eps:eps + lambda/2 tr(eps)^2)` with `eps = sym(R^T F) - I`.
    ///
    /// With `R` the sign-fixed polar rotation (the rotation maximising `tr(R^T F)`), the energy is
    /// stationary in `R`, so [`TetElement::add_force`] is exactly its negative gradient, inverted
    /// elements included; the energy is continuous through `det F = 0`.
    pub fn corotational_energy(&self, r: &Matrix3<f64>, x: &[Vector3<f64>]) -> f64 {
        let mut grad = Matrix3::zeros();
        for j in 0..4 {
            let u = r.tr_mul(&x[self.nodes[j]]) - self.rest[j];
            grad += u * self.gradients[j].transpose();
        }
        let strain = (grad + grad.transpose()) * 0.5;
        let (lv, mv) = self.lame_volume;
        mv * strain.norm_squared() + 0.5 * lv * strain.trace().powi(2)
    }

    /// Strain energy (J) of the linear model, `1/2 u^T K_e u` with `u = x_e - X_e`.
    pub fn linear_energy(&self, x: &[Vector3<f64>]) -> f64 {
        let u = [0, 1, 2, 3].map(|j| x[self.nodes[j]] - self.rest[j]);
        let mut e = 0.0;
        for i in 0..4 {
            for j in 0..4 {
                e += u[i].dot(&(self.stiffness[i][j] * u[j]));
            }
        }
        0.5 * e
    }
}
