//! [`MpmSolver`]: construction, the step driver, and the observers of the
//! [`deform_core::solver::Solver`] trait.

use std::sync::Arc;

use deform_core::collider::{Collider, ColliderState};
use deform_core::solver::{
    row_major, Diagnostics, FrameData, ProbeReading, Solver, StepError, Wrench,
};
use deform_core::{Mat3, PlasticState, Real, Vec3};
use rayon::prelude::*;

use crate::cfl::{current_wave_speed, stable_dt, Extremes};
use crate::error::MpmError;
use crate::grid::{Grid, LOCAL_NODES};
use crate::grid_update::Partial;
use crate::history::{energy_one, kirchhoff_one};
use crate::kernel::{Cubic, Quadratic, Stencil};
use crate::params::{Body, Kernel, MaterialGroup, MpmParams, Probe, Transfer, Volume};
use crate::particles::Particles;

#[derive(Clone, Debug)]
pub(crate) struct ProbeState {
    pub(crate) probe: Probe,
    pub(crate) ids: Vec<u32>,
    pub(crate) momentum_before: [f64; 3],
    pub(crate) force: [f64; 3],
}

/// An MLS-MPM solver over a sparse block grid, generic over the scalar (`f32`, `f64`).
///
/// Build it with [`MpmSolver::new`], advance it with [`Solver::step`]; everything it
/// reports is `f64` and SI.
pub struct MpmSolver<T: Real> {
    pub(crate) params: MpmParams,
    pub(crate) materials: Vec<MaterialGroup<T>>,
    pub(crate) invertible: Vec<bool>,
    pub(crate) plastic: Vec<bool>,
    pub(crate) any_plastic: bool,
    /// Whether some particle's law has a history (`history.rs`).
    pub(crate) any_history: bool,
    pub(crate) parts: Particles<T>,
    pub(crate) grid: Grid<T>,
    pub(crate) colliders: Vec<Collider>,
    pub(crate) collider_states: Vec<ColliderState>,
    pub(crate) wrenches: Vec<Wrench>,
    pub(crate) wall_wrench: Wrench,
    pub(crate) partials: Vec<Partial>,
    pub(crate) probes: Vec<ProbeState>,
    pub(crate) time: f64,
    pub(crate) steps: u64,
    pub(crate) vmax: f64,
    pub(crate) c_wave: f64,
    /// Rest wave speed c₀ = sqrt(M / ρ) per material (0 where unused), m/s.
    pub(crate) c_rest: Vec<f64>,
    /// Fastest wave speed in the current deformation (`cfl.rs`), ≥ `c_wave`, m/s.
    pub(crate) c_now: f64,
    pub(crate) cfl_scratch: Vec<Extremes>,
    pub(crate) flowed: usize,
    pool: Option<Arc<rayon::ThreadPool>>,
    pub(crate) timings: PhaseTimes,
    /// Scratch of the particle push-out (`pushout.rs`).
    pub(crate) pushout_partials: Vec<[f64; 6]>,
    /// Per-particle normal contacts of the current step (`particle_contact.rs`).
    pub(crate) touch: Vec<crate::particle_contact::Touch>,
    /// The normal impulses of `particle_contact.rs` per collider, this step.
    pub(crate) contact_wrenches: Vec<Wrench>,
    /// Per-node normal impulses of the current step (`particle_contact.rs`).
    pub(crate) node_touch: Vec<crate::particle_contact::NodeTouch>,
    /// κ M per material for `particle_contact.rs` (M = ρ c₀², the P-wave modulus), Pa.
    pub(crate) contact_stiffness: Vec<f64>,
    /// τ and Ψ of the end-of-step state, once diagnostics are read (`energy.rs`).
    pub(crate) pre: crate::energy::Precomputed<T>,
}

/// Cumulative wall-clock seconds spent in each phase of the step since construction
/// (or the last [`MpmSolver::reset_phase_times`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    /// Binning (block map, counting sort, colours, grid clear) and the periodic re-order.
    pub bin: f64,
    /// P2G including the stress evaluation.
    pub p2g: f64,
    /// Grid update with walls and colliders.
    pub grid_update: f64,
    /// G2P with the F update and the state checks.
    pub g2p: f64,
    /// Plastic return, and the history update of laws with a history.
    pub plastic: f64,
    /// The wave-speed estimate of the CFL limit (`cfl.rs`).
    pub cfl: f64,
    /// Steps timed.
    pub steps: u64,
}

fn bad_param(name: &'static str, why: impl Into<String>) -> MpmError {
    MpmError::InvalidParam {
        name,
        why: why.into(),
    }
}

fn check_params(p: &MpmParams) -> Result<(), MpmError> {
    if !(p.dx.is_finite() && p.dx > 0.0) {
        return Err(bad_param(
            "dx",
            format!("must be finite and > 0, got {}", p.dx),
        ));
    }
    for d in 0..3 {
        let (a, b) = (p.domain_min[d], p.domain_max[d]);
        if !(a.is_finite() && b.is_finite()) || b - a < 4.0 * p.dx {
            return Err(bad_param("domain_max", format!("the domain must be finite and at least 4 dx wide on every axis, got [{a}, {b}] on axis {d}")));
        }
        if ((b - a) / p.dx).round() > 4.0e6 {
            return Err(bad_param("dx", "more than 4 million cells along an axis"));
        }
    }
    if !(p.cfl > 0.0 && p.cfl <= 1.0) {
        return Err(bad_param(
            "cfl",
            format!("must be in (0, 1], got {}", p.cfl),
        ));
    }
    if !(0.0..=1.0).contains(&p.flip_ratio) {
        return Err(bad_param(
            "flip_ratio",
            format!("must be in [0, 1], got {}", p.flip_ratio),
        ));
    }
    if !p.gravity.iter().all(|g| g.is_finite()) {
        return Err(bad_param("gravity", "must be finite"));
    }
    if !(p.wall_thickness.is_finite() && p.wall_thickness >= 0.0) {
        return Err(bad_param(
            "wall_thickness",
            format!("must be finite and ≥ 0, got {}", p.wall_thickness),
        ));
    }
    if !(p.wall_friction.is_finite() && p.wall_friction >= 0.0) {
        return Err(bad_param(
            "wall_friction",
            format!("must be finite and ≥ 0, got {}", p.wall_friction),
        ));
    }
    if p.sort_every == 0 {
        return Err(bad_param("sort_every", "must be ≥ 1"));
    }
    if p.threads == Some(0) {
        return Err(bad_param("threads", "must be ≥ 1"));
    }
    Ok(())
}

fn skew<T: Real>(w: [f64; 3]) -> Mat3<T> {
    Mat3::new(0.0, -w[2], w[1], w[2], 0.0, -w[0], -w[1], w[0], 0.0).map(T::lit)
}

impl<T: Real> MpmSolver<T> {
    /// Builds a solver.
    ///
    /// * `params`: domain, spacing, kernel, transfer, walls, threads ([`MpmParams`]).
    /// * `materials`: the laws with their densities; bodies refer to them by index.
    /// * `bodies`: the particles ([`Body`]); masses are ρ V⁰.
    /// * `colliders`: rigid colliders applied to grid nodes after the grid update.
    /// * `probes`: regions whose particles (chosen now) are reported every step.
    pub fn new(
        params: MpmParams,
        materials: Vec<MaterialGroup<T>>,
        bodies: Vec<Body>,
        colliders: Vec<Collider>,
        probes: Vec<Probe>,
    ) -> Result<Self, MpmError> {
        check_params(&params)?;
        for m in &materials {
            if !(m.density.is_finite() && m.density > 0.0) {
                return Err(MpmError::InvalidMaterial {
                    name: m.name.clone(),
                    why: format!("density must be finite and > 0, got {}", m.density),
                });
            }
        }
        for c in &colliders {
            c.validate()?;
        }
        // Particle ids and indices are u32.
        let total: usize = bodies.iter().map(|b| b.positions.len()).sum();
        if total > u32::MAX as usize {
            return Err(bad_param(
                "bodies",
                format!("{total} particles, more than {} (ids are 32-bit)", u32::MAX),
            ));
        }
        let mut parts = Particles::<T>::default();
        for (bi, body) in bodies.iter().enumerate() {
            let group = materials
                .get(body.material)
                .ok_or(MpmError::UnknownMaterial {
                    body: bi,
                    material: body.material,
                    count: materials.len(),
                })?;
            let bad = |why: String| MpmError::InvalidBody { body: bi, why };
            if !(body
                .velocity
                .iter()
                .chain(&body.angular_velocity)
                .all(|x| x.is_finite()))
            {
                return Err(bad("velocity and angular_velocity must be finite".into()));
            }
            if !body
                .deformation_gradient
                .iter()
                .flatten()
                .all(|x| x.is_finite())
            {
                return Err(bad("deformation_gradient must be finite".into()));
            }
            for (i, x) in body.positions.iter().enumerate() {
                let inside = (0..3).all(|d| {
                    x[d].is_finite() && x[d] >= params.domain_min[d] && x[d] <= params.domain_max[d]
                });
                if !inside {
                    return Err(MpmError::OutsideDomain {
                        body: bi,
                        index: i,
                        position: *x,
                        min: params.domain_min,
                        max: params.domain_max,
                    });
                }
            }
            let volumes: Vec<f64> = match &body.volume {
                Volume::Uniform(v) => vec![*v; body.positions.len()],
                Volume::PerParticle(v) => {
                    if v.len() != body.positions.len() {
                        return Err(bad(format!(
                            "{} volumes for {} particles",
                            v.len(),
                            body.positions.len()
                        )));
                    }
                    v.clone()
                }
                Volume::FromGridDensity => volumes_from_grid_density(&body.positions, &params),
            };
            if let Some(v) = volumes.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                return Err(bad(format!(
                    "particle volumes must be finite and > 0, got {v}"
                )));
            }
            let n = body.positions.len().max(1) as f64;
            let center = body.center.unwrap_or_else(|| {
                std::array::from_fn(|d| body.positions.iter().map(|x| x[d]).sum::<f64>() / n)
            });
            let w = Vec3::from(body.angular_velocity);
            let c = skew::<T>(body.angular_velocity);
            let g = body.deformation_gradient;
            let f = Mat3::new(
                g[0][0], g[0][1], g[0][2], g[1][0], g[1][1], g[1][2], g[2][0], g[2][1], g[2][2],
            )
            .map(T::lit);
            for (x, &vol) in body.positions.iter().zip(&volumes) {
                let xv = Vec3::from(*x);
                let v = Vec3::from(body.velocity) + w.cross(&(xv - Vec3::from(center)));
                parts.push(
                    xv.map(T::lit),
                    v.map(T::lit),
                    c,
                    f,
                    T::lit(vol),
                    T::lit(vol * group.density),
                    body.material as u32,
                );
            }
        }
        let invertible: Vec<bool> = materials.iter().map(|m| m.law.invertible()).collect();
        let plastic: Vec<bool> = materials.iter().map(|m| m.law.has_plasticity()).collect();
        let any_plastic = parts.material.iter().any(|&m| plastic[m as usize]);
        if any_plastic {
            parts.plastic = vec![PlasticState::default(); parts.len()];
        }
        // Laws with a history (`history.rs`): a row per particle, initialised from F₀.
        let width = parts
            .material
            .iter()
            .filter_map(|&m| materials[m as usize].law.history().map(|h| h.len()))
            .max()
            .unwrap_or(0);
        let any_history = width > 0;
        if any_history {
            parts.history_width = width;
            parts.history = vec![T::zero(); parts.len() * width];
            for s in 0..parts.len() {
                if let Some(h) = materials[parts.material[s] as usize].law.history() {
                    let n = h.len();
                    h.init(
                        &parts.f[s],
                        parts.id[s],
                        &mut parts.history[s * width..s * width + n],
                    );
                }
            }
            for m in &materials {
                if let Some(e) = m.law.take_error() {
                    return Err(MpmError::InvalidMaterial {
                        name: m.name.clone(),
                        why: format!("initialising the particles' history: {e}"),
                    });
                }
            }
        }
        let mut used = vec![false; materials.len()];
        for &m in &parts.material {
            used[m as usize] = true;
        }
        let c_rest: Vec<f64> = materials
            .iter()
            .zip(&used)
            .map(|(m, u)| {
                if *u {
                    (m.law.p_wave_modulus().to_f64() / m.density).sqrt()
                } else {
                    0.0
                }
            })
            .collect();
        let c_wave = c_rest.iter().cloned().fold(0.0, f64::max);
        let mut cfl_scratch = Vec::new();
        let c_now = current_wave_speed(&parts, &materials, &c_rest, &mut cfl_scratch);
        let mut probe_states = Vec::with_capacity(probes.len());
        for p in probes {
            if !(0..3).all(|d| p.min[d].is_finite() && p.max[d].is_finite() && p.min[d] <= p.max[d])
            {
                return Err(MpmError::InvalidProbe {
                    name: p.name.clone(),
                    why: format!("min {:?} must be ≤ max {:?} and finite", p.min, p.max),
                });
            }
            let ids: Vec<u32> = (0..parts.len())
                .filter(|&i| {
                    (0..3).all(|d| {
                        let x = parts.x[i][d].to_f64();
                        x >= p.min[d] && x <= p.max[d]
                    })
                })
                .map(|i| i as u32)
                .collect();
            probe_states.push(ProbeState {
                probe: p,
                ids,
                momentum_before: [0.0; 3],
                force: [0.0; 3],
            });
        }
        let pool = match params.threads {
            Some(n) => Some(Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| MpmError::ThreadPool {
                        threads: n,
                        why: e.to_string(),
                    })?,
            )),
            None => None,
        };
        let vmax = parts
            .v
            .iter()
            .map(|v| v.norm().to_f64())
            .fold(0.0, f64::max);
        let nc = colliders.len();
        let contact_stiffness = materials
            .iter()
            .zip(&c_rest)
            .map(|(m, c)| crate::particle_contact::KAPPA * m.density * c * c)
            .collect();
        let pre = crate::energy::Precomputed::new(&materials);
        Ok(Self {
            params,
            materials,
            invertible,
            plastic,
            any_plastic,
            any_history,
            parts,
            grid: Grid::default(),
            colliders,
            collider_states: Vec::with_capacity(nc),
            wrenches: vec![Wrench::default(); nc],
            wall_wrench: Wrench::default(),
            partials: Vec::new(),
            probes: probe_states,
            time: 0.0,
            steps: 0,
            vmax,
            c_wave,
            c_rest,
            c_now,
            cfl_scratch,
            flowed: 0,
            pool,
            timings: PhaseTimes::default(),
            pushout_partials: Vec::new(),
            touch: Vec::new(),
            contact_wrenches: Vec::new(),
            contact_stiffness,
            node_touch: Vec::new(),
            pre,
        })
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &MpmParams {
        &self.params
    }

    /// The material groups.
    pub fn materials(&self) -> &[MaterialGroup<T>] {
        &self.materials
    }

    /// The particle columns (in storage order; see [`Particles::ids`]).
    pub fn particles(&self) -> &Particles<T> {
        &self.parts
    }

    /// Mutable particle columns (to perturb a state in tests or drivers).
    pub fn particles_mut(&mut self) -> &mut Particles<T> {
        self.pre.invalidate();
        &mut self.parts
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Grid blocks (4³ nodes each) allocated in the last step.
    pub fn block_count(&self) -> usize {
        self.grid.block_count()
    }

    /// The force (N) and torque about the origin (N m) the domain walls exerted on the
    /// material in the last step.
    pub fn wall_wrench(&self) -> Wrench {
        self.wall_wrench
    }

    /// The probe regions, in the order given.
    pub fn probes(&self) -> impl Iterator<Item = &Probe> + '_ {
        self.probes.iter().map(|p| &p.probe)
    }

    /// Number of particles each probe follows (chosen at t = 0).
    pub fn probe_sizes(&self) -> Vec<usize> {
        self.probes.iter().map(|p| p.ids.len()).collect()
    }

    /// The contact spring of the particle tool contact per material, κ M (Pa; M = ρ c₀²
    /// the P-wave modulus, 0 for a material no particle uses): `particle_contact.rs`.
    pub fn contact_stiffness(&self) -> &[f64] {
        &self.contact_stiffness
    }

    /// The colliders, in the order given.
    pub fn colliders(&self) -> &[Collider] {
        &self.colliders
    }

    /// Particles that flowed plastically in the last step.
    pub fn plastic_flow_count(&self) -> usize {
        self.flowed
    }

    /// Cumulative time per phase (see [`PhaseTimes`]).
    pub fn phase_times(&self) -> PhaseTimes {
        self.timings
    }

    /// Zeroes the phase timers.
    pub fn reset_phase_times(&mut self) {
        self.timings = PhaseTimes::default();
    }

    /// The largest P-wave speed of the materials in use, at rest, m/s.
    pub fn wave_speed(&self) -> f64 {
        self.c_wave
    }

    /// The fastest wave speed of the particles in their current deformation (≥ the
    /// rest [`wave_speed`](Self::wave_speed)), m/s: the c_wave of the CFL limit
    /// (`cfl.rs` has the estimate).
    pub fn current_wave_speed(&self) -> f64 {
        self.c_now
    }

    /// Re-evaluates [`current_wave_speed`](Self::current_wave_speed) from the particles.
    pub(crate) fn update_wave_speed(&mut self) {
        self.c_now = current_wave_speed(
            &self.parts,
            &self.materials,
            &self.c_rest,
            &mut self.cfl_scratch,
        );
    }

    fn run<R: Send>(&mut self, f: impl FnOnce(&mut Self) -> R + Send) -> R {
        match self.pool.clone() {
            Some(p) => p.install(|| f(self)),
            None => f(self),
        }
    }

    /// The first failure a law recorded during the step, located at the first particle
    /// of that material whose state is not finite (else its first particle).
    pub(crate) fn material_failure(&self) -> Option<StepError> {
        let (m, why) = (0..self.materials.len())
            .find_map(|m| Some((m, self.materials[m].law.take_error()?)))?;
        let pa = &self.parts;
        let of_m = |s: &usize| pa.material[*s] as usize == m;
        let slot = (0..pa.len())
            .filter(of_m)
            .find(|&s| {
                !pa.x[s]
                    .iter()
                    .chain(pa.v[s].iter())
                    .chain(pa.f[s].iter())
                    .chain(pa.history_row(s))
                    .all(|q| q.is_finite())
            })
            .or_else(|| (0..pa.len()).find(of_m))
            .unwrap_or(0);
        Some(StepError::MaterialFailed {
            particle: pa.id.get(slot).map_or(0, |&i| i as usize),
            material: self.materials[m].name.clone(),
            why: why.to_string(),
        })
    }

    pub(crate) fn classify(&self, slot: usize) -> StepError {
        let pa = &self.parts;
        let particle = pa.id[slot] as usize;
        let mat = pa.material[slot] as usize;
        let material = self.materials[mat].name.clone();
        let position: [f64; 3] = std::array::from_fn(|d| pa.x[slot][d].to_f64());
        let finite = pa.x[slot]
            .iter()
            .chain(pa.v[slot].iter())
            .chain(pa.f[slot].iter())
            .all(|q| q.is_finite());
        if !finite {
            // A law that failed (a plugin) kept its message: report it, this particle's
            // material first.
            let failed = std::iter::once(mat)
                .chain(0..self.materials.len())
                .find_map(|m| Some((m, self.materials[m].law.take_error()?)));
            if let Some((m, why)) = failed {
                return StepError::MaterialFailed {
                    particle,
                    material: self.materials[m].name.clone(),
                    why: why.to_string(),
                };
            }
            return StepError::NonFinite {
                particle,
                material,
                position,
            };
        }
        let j = pa.f[slot].determinant();
        if !self.invertible[mat] && j <= T::zero() {
            return StepError::Inverted {
                particle,
                material,
                jacobian: j.to_f64(),
                position,
            };
        }
        let inside = (0..3).all(|d| {
            position[d] >= self.params.domain_min[d] && position[d] <= self.params.domain_max[d]
        });
        if inside {
            // The G2P check's sum overflowed although each entry is finite.
            return StepError::NonFinite {
                particle,
                material,
                position,
            };
        }
        StepError::LeftDomain {
            particle,
            material,
            position,
        }
    }
}

/// V⁰ from the grid number density (`Volume::FromGridDensity`), quadratic kernel.
fn volumes_from_grid_density(x: &[[f64; 3]], p: &MpmParams) -> Vec<f64> {
    use std::collections::HashMap;
    let weights = |x: &[f64; 3]| {
        let st = crate::kernel::stencil::<f64, Quadratic>(
            &Vec3::from(*x),
            &Vec3::from(p.domain_min),
            1.0 / p.dx,
        );
        let mut out = Vec::with_capacity(27);
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    out.push((
                        [
                            st.base[0] + i as i32,
                            st.base[1] + j as i32,
                            st.base[2] + k as i32,
                        ],
                        st.w[0][i] * st.w[1][j] * st.w[2][k],
                    ));
                }
            }
        }
        out
    };
    let mut mass: HashMap<[i32; 3], f64> = HashMap::new();
    for xi in x {
        for (n, w) in weights(xi) {
            *mass.entry(n).or_insert(0.0) += w;
        }
    }
    let h3 = p.dx.powi(3);
    x.iter()
        .map(|xi| {
            let rho: f64 = weights(xi).iter().map(|(n, w)| w * mass[n]).sum::<f64>() / h3;
            1.0 / rho
        })
        .collect()
}

/// Partial sums of the diagnostics over a chunk of particles.
#[derive(Clone, Copy, Default)]
struct DiagSum {
    ke: f64,
    pe: f64,
    psi: f64,
    p: [f64; 3],
    l: [f64; 3],
    mx: [f64; 3],
    m: f64,
    jmin: f64,
}

const DIAG_CHUNK: usize = 4096;

impl<T: Real> MpmSolver<T> {
    fn diag_chunk(&self, range: std::ops::Range<usize>) -> DiagSum {
        let pa = &self.parts;
        let apic = self.params.transfer == Transfer::Apic;
        let d_inv = match self.params.kernel {
            Kernel::Quadratic => Quadratic::D_INV_DX2,
            Kernel::Cubic => Cubic::D_INV_DX2,
        };
        let dd = self.params.dx * self.params.dx / d_inv;
        let g = self.params.gravity;
        let mut s = DiagSum {
            jmin: f64::INFINITY,
            ..Default::default()
        };
        let mut psi = [T::zero(); 64];
        // Ψ of the fused laws' particles, when the step's last pass wrote it (`energy.rs`).
        let pre = self.pre.energy_at(self.steps);
        let mut k = range.start;
        while k < range.end {
            let mat = pa.material[k];
            let mut e = k + 1;
            while e < range.end && e - k < 64 && pa.material[e] == mat {
                e += 1;
            }
            let law = &self.materials[mat as usize].law;
            match (pre.filter(|(_, fused)| fused[mat as usize]), law.history()) {
                (Some((psi_pre, _)), _) => psi[..e - k].copy_from_slice(&psi_pre[k..e]),
                (None, Some(h)) => {
                    for i in k..e {
                        psi[i - k] = energy_one(pa, h, i);
                    }
                }
                (None, None) => law.energy_density_batch(&pa.f[k..e], &mut psi[..e - k]),
            }
            for i in k..e {
                s.psi += (pa.vol0[i] * psi[i - k]).to_f64();
            }
            k = e;
        }
        for i in range {
            let m = pa.mass[i].to_f64();
            let x: [f64; 3] = std::array::from_fn(|d| pa.x[i][d].to_f64());
            let v: [f64; 3] = std::array::from_fn(|d| pa.v[i][d].to_f64());
            s.ke += 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            s.pe -= m * (g[0] * x[0] + g[1] * x[1] + g[2] * x[2]);
            let c = pa.c[i].map(|q| q.to_f64());
            let aff = if apic {
                [
                    c[(2, 1)] - c[(1, 2)],
                    c[(0, 2)] - c[(2, 0)],
                    c[(1, 0)] - c[(0, 1)],
                ]
            } else {
                [0.0; 3]
            };
            let l = [
                x[1] * v[2] - x[2] * v[1],
                x[2] * v[0] - x[0] * v[2],
                x[0] * v[1] - x[1] * v[0],
            ];
            for d in 0..3 {
                s.p[d] += m * v[d];
                s.l[d] += m * (l[d] + dd * aff[d]);
                s.mx[d] += m * x[d];
            }
            s.m += m;
            let mut j = pa.f[i].determinant().to_f64();
            if let Some(ps) = pa.plastic.get(i) {
                j *= ps.volume_ratio.to_f64();
            }
            s.jmin = s.jmin.min(j);
        }
        s
    }

    fn diagnostics_impl(&self) -> Diagnostics {
        let n = self.parts.len();
        let chunks: Vec<DiagSum> = (0..n.div_ceil(DIAG_CHUNK))
            .into_par_iter()
            .map(|c| self.diag_chunk(c * DIAG_CHUNK..((c + 1) * DIAG_CHUNK).min(n)))
            .collect();
        let mut t = DiagSum {
            jmin: f64::INFINITY,
            ..Default::default()
        };
        for c in chunks {
            t.ke += c.ke;
            t.pe += c.pe;
            t.psi += c.psi;
            t.m += c.m;
            t.jmin = t.jmin.min(c.jmin);
            for d in 0..3 {
                t.p[d] += c.p[d];
                t.l[d] += c.l[d];
                t.mx[d] += c.mx[d];
            }
        }
        let com = if t.m > 0.0 {
            t.mx.map(|q| q / t.m)
        } else {
            [0.0; 3]
        };
        Diagnostics {
            kinetic_energy: t.ke,
            elastic_energy: t.psi,
            potential_energy: t.pe,
            momentum: t.p,
            angular_momentum: t.l,
            center_of_mass: com,
            min_jacobian: if n > 0 { t.jmin } else { 1.0 },
        }
    }
}

impl<T: Real> Solver for MpmSolver<T> {
    fn save_state(&self, out: &mut Vec<u8>) -> bool {
        MpmSolver::save_state(self, out);
        true
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        MpmSolver::restore_state(self, bytes).map_err(|e| e.to_string())
    }

    fn particle_count(&self) -> usize {
        self.parts.len()
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn step_count(&self) -> Option<u64> {
        Some(self.steps)
    }

    fn stable_dt(&self) -> f64 {
        stable_dt(self.params.cfl, self.params.dx, self.c_now, self.vmax)
    }

    fn step(&mut self, dt: f64) -> Result<(), StepError> {
        let limit = stable_dt(1.0, self.params.dx, self.c_now, self.vmax);
        if !(dt.is_finite() && dt > 0.0) {
            return Err(StepError::Unstable {
                dt,
                limit,
                why: "dt must be finite and > 0".into(),
            });
        }
        if dt > limit {
            return Err(StepError::Unstable {
                dt,
                limit,
                why: "CFL: dt > dx / (c_wave + |v|max)".into(),
            });
        }
        let flip = self.params.transfer == Transfer::PicFlip;
        match (self.params.kernel, flip) {
            (Kernel::Quadratic, false) => self.run(|s| s.step_impl::<Quadratic, 0>(dt)),
            (Kernel::Quadratic, true) => self.run(|s| s.step_impl::<Quadratic, LOCAL_NODES>(dt)),
            (Kernel::Cubic, false) => self.run(|s| s.step_impl::<Cubic, 0>(dt)),
            (Kernel::Cubic, true) => self.run(|s| s.step_impl::<Cubic, LOCAL_NODES>(dt)),
        }
    }

    fn diagnostics(&self) -> Diagnostics {
        self.pre.want();
        match &self.pool {
            Some(p) => p.install(|| self.diagnostics_impl()),
            None => self.diagnostics_impl(),
        }
    }

    fn collider_wrenches(&self, out: &mut Vec<Wrench>) {
        out.clear();
        out.extend_from_slice(&self.wrenches);
    }

    fn probe_readings(&self, out: &mut Vec<ProbeReading>) {
        out.clear();
        for pr in &self.probes {
            let pa = &self.parts;
            let n = pr.ids.len().max(1) as f64;
            let mut r = ProbeReading {
                force: pr.force,
                ..Default::default()
            };
            for &id in &pr.ids {
                let s = pa.slot_of[id as usize] as usize;
                for d in 0..3 {
                    r.position[d] += pa.x[s][d].to_f64() / n;
                    r.velocity[d] += pa.v[s][d].to_f64() / n;
                }
            }
            out.push(r);
        }
    }

    fn frame(&self, frame: &mut FrameData) {
        let pa = &self.parts;
        let n = pa.len();
        frame.clear();
        frame.position.resize(n, [0.0; 3]);
        frame.velocity.resize(n, [0.0; 3]);
        frame.jacobian.resize(n, 0.0);
        frame.von_mises.resize(n, 0.0);
        frame.plastic_strain.resize(n, 0.0);
        frame.material_id.resize(n, 0);
        frame.stress.resize(n, [0.0; 9]);
        frame.deformation_gradient.resize(n, [0.0; 9]);
        frame.id.resize(n, 0);
        let mut pk = [Mat3::<T>::zeros(); 64];
        let mut k = 0;
        while k < n {
            let mat = pa.material[k];
            let mut e = k + 1;
            while e < n && e - k < 64 && pa.material[e] == mat {
                e += 1;
            }
            let law = &self.materials[mat as usize].law;
            let history = law.history();
            match history {
                // τ of the row, kept in `pk`.
                Some(h) => {
                    for s in k..e {
                        pk[s - k] = kirchhoff_one(pa, h, s);
                    }
                }
                None => law.first_piola_batch(&pa.f[k..e], &mut pk[..e - k]),
            }
            for s in k..e {
                let id = pa.id[s] as usize;
                let f = pa.f[s].map(|q| q.to_f64());
                let je = f.determinant();
                let tau = match history {
                    Some(_) => pk[s - k].map(|q| q.to_f64()),
                    None => pk[s - k].map(|q| q.to_f64()) * f.transpose(),
                };
                let sigma = if je != 0.0 { tau / je } else { tau };
                let dev = sigma - Mat3::identity() * (sigma.trace() / 3.0);
                frame.position[id] = std::array::from_fn(|d| pa.x[s][d].to_f64());
                frame.velocity[id] = std::array::from_fn(|d| pa.v[s][d].to_f64());
                let (vr, ep) = match history {
                    // F is the total gradient; the law may name its plastic strain.
                    Some(h) => (
                        1.0,
                        h.plastic_strain(crate::history::row(pa, h, s))
                            .map_or(0.0, |q| q.to_f64()),
                    ),
                    None => pa.plastic.get(s).map_or((1.0, 0.0), |p| {
                        (p.volume_ratio.to_f64(), p.plastic_strain.to_f64())
                    }),
                };
                frame.jacobian[id] = je * vr;
                frame.von_mises[id] = (1.5 * dev.norm_squared()).sqrt();
                frame.plastic_strain[id] = ep;
                frame.material_id[id] = mat;
                frame.stress[id] = row_major(&sigma);
                frame.deformation_gradient[id] = row_major(&f);
                frame.id[id] = pa.id[s];
            }
            k = e;
        }
    }
}

impl<T: Real> std::fmt::Debug for MpmSolver<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MpmSolver")
            .field("particles", &self.parts.len())
            .field("time", &self.time)
            .field("steps", &self.steps)
            .field("blocks", &self.grid.block_count())
            .finish_non_exhaustive()
    }
}
