//! A small serial, dense-grid, obviously-correct MLS-MPM (APIC, quadratic or cubic
//! B-spline, `Separate`/`None` walls, gravity), written like Taichi's mpm88 and used
//! as the test oracle of the optimised [`crate::MpmSolver`]. `f64` only.

use std::sync::Arc;

use deform_core::{Mat3, Material, Vec3};

/// Dense reference MPM state.
pub struct ReferenceMpm {
    /// Domain lower corner, m.
    pub origin: Vec3<f64>,
    /// Grid spacing, m.
    pub dx: f64,
    /// Cells per axis (nodes 0 ..= n, plus a margin of 2 below and above).
    pub n: usize,
    /// Cubic (true) or quadratic kernel.
    pub cubic: bool,
    /// Gravity, m/s².
    pub gravity: Vec3<f64>,
    /// Wall thickness in nodes (0 = no walls); the walls are `Separate`, frictionless.
    pub wall: i64,
    /// Positions, velocities, affine fields, deformation gradients.
    pub x: Vec<Vec3<f64>>,
    /// Velocities, m/s.
    pub v: Vec<Vec3<f64>>,
    /// APIC affine velocity, 1/s.
    pub c: Vec<Mat3<f64>>,
    /// Deformation gradients.
    pub f: Vec<Mat3<f64>>,
    /// Masses, kg.
    pub m: Vec<f64>,
    /// Rest volumes, m³.
    pub vol: Vec<f64>,
    /// One law for all particles.
    pub law: Arc<dyn Material<f64>>,
}

const PAD: i64 = 2;

impl ReferenceMpm {
    fn weights(&self, x: &Vec3<f64>) -> ([i64; 3], [[f64; 4]; 3], [f64; 3]) {
        let mut base = [0; 3];
        let mut w = [[0.0; 4]; 3];
        let mut fr = [0.0; 3];
        for d in 0..3 {
            let f = (x[d] - self.origin[d]) / self.dx;
            let b = if self.cubic {
                f.floor() - 1.0
            } else {
                (f - 0.5).floor()
            };
            let t = f - b;
            w[d] = if self.cubic {
                let n = |d: f64| 0.5 * d * d * d - d * d + 2.0 / 3.0;
                [
                    (2.0 - t).powi(3) / 6.0,
                    n(t - 1.0),
                    n(2.0 - t),
                    (t - 1.0).powi(3) / 6.0,
                ]
            } else {
                [
                    0.5 * (1.5 - t).powi(2),
                    0.75 - (t - 1.0).powi(2),
                    0.5 * (t - 0.5).powi(2),
                    0.0,
                ]
            };
            base[d] = b as i64;
            fr[d] = t;
        }
        (base, w, fr)
    }

    /// All (node index, weight, offset x_i − x_p) of particle p's stencil.
    fn stencil(&self, p: usize) -> Vec<(usize, f64, Vec3<f64>)> {
        let (base, w, fr) = self.weights(&self.x[p]);
        let k = if self.cubic { 4 } else { 3 };
        let side = self.n as i64 + 1 + 2 * PAD;
        let mut out = Vec::new();
        for i in 0..k {
            for j in 0..k {
                for l in 0..k {
                    let node = [base[0] + i as i64, base[1] + j as i64, base[2] + l as i64];
                    let idx = node.iter().fold(0, |a, &q| a * side + (q + PAD)) as usize;
                    let off =
                        Vec3::new(i as f64 - fr[0], j as f64 - fr[1], l as f64 - fr[2]) * self.dx;
                    out.push((idx, w[0][i] * w[1][j] * w[2][l], off));
                }
            }
        }
        out
    }

    /// One step of `dt` seconds.
    pub fn step(&mut self, dt: f64) {
        let side = self.n + 1 + 2 * PAD as usize;
        let d_inv = if self.cubic { 3.0 } else { 4.0 } / (self.dx * self.dx);
        let mut gm = vec![0.0; side * side * side];
        let mut gv = vec![Vec3::zeros(); side * side * side];
        for p in 0..self.x.len() {
            let tau = self.law.first_piola(&self.f[p]) * self.f[p].transpose();
            let a = self.c[p] * self.m[p] - tau * (dt * self.vol[p] * d_inv);
            for (i, w, off) in self.stencil(p) {
                gm[i] += w * self.m[p];
                gv[i] += (self.v[p] * self.m[p] + a * off) * w;
            }
        }
        for i in 0..gm.len() {
            if gm[i] > 0.0 {
                gv[i] = gv[i] / gm[i] + self.gravity * dt;
                let node = [i / (side * side), i / side % side, i % side].map(|q| q as i64 - PAD);
                for d in 0..3 {
                    if self.wall > 0
                        && ((node[d] < self.wall && gv[i][d] < 0.0)
                            || (node[d] > self.n as i64 - self.wall && gv[i][d] > 0.0))
                    {
                        gv[i][d] = 0.0;
                    }
                }
            }
        }
        for p in 0..self.x.len() {
            let mut v = Vec3::zeros();
            let mut b = Mat3::zeros();
            for (i, w, off) in self.stencil(p) {
                v += gv[i] * w;
                b += gv[i] * off.transpose() * w;
            }
            self.v[p] = v;
            self.c[p] = b * d_inv;
            self.x[p] += v * dt;
            self.f[p] = (Mat3::identity() + self.c[p] * dt) * self.f[p];
        }
    }
}
