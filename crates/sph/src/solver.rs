//! [`SphSolver`]: the state, its construction from bodies and boundary conditions, and
//! the [`deform_core::solver::Solver`] implementation.

use std::sync::Arc;

use deform_core::material::{wave_speed, Increment};
use deform_core::solver::{
    row_major, Diagnostics, FrameData, ProbeReading, Solver, StepError, Wrench,
};
use deform_core::{Mat3, Material, PlasticState, Vec3};
use rayon::prelude::*;

use deform_core::collider::Collider;

use crate::boundary::{Contact, Kinematic, Load, Prescribed, Probe, Region};
use crate::corrected_gradient::CorrectedGradients;
use crate::error::SphError;
use crate::forces::{Fields, Group, Model, Plastic};
use crate::history::History;
use crate::implicit::{self, ImplicitState, NewtonStats, Problem};
use crate::kugelstadt2021_hourglass::pair_weights;
use crate::neighbours::{closest_distances, NeighbourLists, NeighbourRule};
pub use crate::params::{Integrator, SphParams, Support};
use crate::particles::ParticleSet;
use crate::penalty::{PenaltyContact, PenaltyTerm};

pub mod checkpoint;

/// One body: particles of one material.
#[derive(Clone)]
pub struct BodySpec {
    /// Rest positions and volumes.
    pub particles: ParticleSet,
    /// The law.
    pub material: Arc<dyn Material<f64>>,
    /// Its name (errors, output).
    pub material_name: String,
    /// Index of the material in the scene's list.
    pub material_id: u32,
    /// Density, kg/m³.
    pub density: f64,
    /// Initial velocity, m/s.
    pub velocity: [f64; 3],
    /// Initial spin: (ω in rad/s, centre in m). A particle at rest position X starts
    /// with `velocity` + ω × (X − centre), as an MPM body with `angular_velocity` does.
    pub angular_velocity: Option<([f64; 3], [f64; 3])>,
    /// Initial uniform deformation F0 about `anchor` (m): x = anchor + F0 (X − anchor)
    /// for every particle that is not fixed.
    pub initial_deformation: Option<([[f64; 3]; 3], [f64; 3])>,
}

/// Boundary conditions and observers.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Boundary {
    /// Regions whose particles never move.
    pub fixed: Vec<Region>,
    /// Regions with prescribed motion.
    pub prescribed: Vec<Prescribed>,
    /// Loads.
    pub loads: Vec<Load>,
    /// Probes, reported in this order.
    pub probes: Vec<Probe>,
    /// Colliders, reported in this order.
    pub colliders: Vec<Collider>,
    /// An initial velocity field v_c = amplitude (X_axis / length)^power on component
    /// `component` for non-fixed particles, added to the bodies' velocities (the bending
    /// test of the clamped bar): (component, axis, amplitude m/s, length m, power).
    pub velocity_profile: Option<(usize, usize, f64, f64, f64)>,
}

/// Counters of the last step (implicit solves).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepStats {
    /// Newton statistics of the last implicit step.
    pub newton: NewtonStats,
    /// Total Newton iterations since the start.
    pub total_newton_iterations: u64,
    /// Steps taken.
    pub steps: u64,
    /// Particles that flowed plastically in the last step.
    pub plastic_flowed: usize,
}

/// The total-Lagrangian SPH solid solver.
pub struct SphSolver {
    params: SphParams,
    model: Model,
    x: Vec<Vec3<f64>>,
    v: Vec<Vec3<f64>>,
    /// Acceleration of the last step (Newmark), m/s².
    a: Vec<Vec3<f64>>,
    fields: Fields,
    plastic: Option<Plastic>,
    /// History rows of laws with a history (`history.rs`); `None` without such a law.
    history: Option<History>,
    kin: Vec<Kinematic>,
    prescribed: Vec<Prescribed>,
    loads: Vec<(Vec<usize>, Vec<f64>, Load)>,
    probes: Vec<(String, Vec<usize>)>,
    colliders: Vec<Collider>,
    collider_force: Vec<Vec3<f64>>,
    f_ext: Vec<Vec3<f64>>,
    time: f64,
    /// End time of the step being taken, s.
    time_next: f64,
    spacing: f64,
    wave_speed: f64,
    forces_valid: bool,
    implicit: Option<ImplicitState>,
    stats: StepStats,
}

impl SphSolver {
    /// Builds a solver. Fails on degenerate neighbourhoods, empty regions, bad params.
    pub fn new(
        bodies: Vec<BodySpec>,
        params: SphParams,
        boundary: Boundary,
    ) -> Result<Self, SphError> {
        let invalid = |name: &str, problem: String| SphError::Invalid {
            name: name.into(),
            problem,
        };
        if bodies.is_empty() {
            return Err(invalid("bodies", "no body given".into()));
        }
        if !(params.hourglass >= 0.0 && params.hourglass.is_finite()) {
            return Err(invalid(
                "hourglass",
                format!("{} must be ≥ 0", params.hourglass),
            ));
        }
        if !(params.damping >= 0.0 && params.damping.is_finite()) {
            return Err(invalid(
                "damping",
                format!("{} must be ≥ 0 (1/s)", params.damping),
            ));
        }
        if !(params.cfl > 0.0 && params.cfl <= 1.0) {
            return Err(invalid("cfl", format!("{} must be in (0, 1]", params.cfl)));
        }
        let mut x0 = Vec::new();
        let mut vol = Vec::new();
        let mut quad = Vec::new();
        let mut mass = Vec::new();
        let mut groups = Vec::new();
        let mut modulus = Vec::new();
        let mut wave = 0.0f64;
        for b in &bodies {
            if !(b.density > 0.0 && b.density.is_finite()) {
                return Err(invalid(
                    "density",
                    format!("{} must be positive (kg/m³)", b.density),
                ));
            }
            if b.particles.is_empty() {
                return Err(invalid(
                    "particles",
                    format!("body of `{}` has no particle", b.material_name),
                ));
            }
            let start = x0.len();
            x0.extend_from_slice(&b.particles.position);
            vol.extend_from_slice(&b.particles.volume);
            if b.particles.quadrature.len() == b.particles.len() {
                quad.extend_from_slice(&b.particles.quadrature);
            } else {
                quad.extend_from_slice(&b.particles.volume);
            }
            mass.extend(b.particles.volume.iter().map(|v| v * b.density));
            let m = b.material.p_wave_modulus();
            modulus.extend(std::iter::repeat_n(m, b.particles.len()));
            wave = wave.max(wave_speed(b.material.as_ref(), b.density));
            groups.push(Group {
                range: start..x0.len(),
                material: b.material.clone(),
                name: b.material_name.clone(),
                material_id: b.material_id,
                plastic: b.material.has_plasticity(),
            });
        }
        let n = x0.len();
        let closest = closest_distances(&x0);
        let mut sorted: Vec<f64> = closest.iter().copied().filter(|d| d.is_finite()).collect();
        sorted.sort_by(f64::total_cmp);
        let spacing = sorted.get(sorted.len() / 2).copied().unwrap_or(1.0);
        let min_spacing = sorted.first().copied().unwrap_or(1.0);
        let rule = match params.support {
            Support::Radius(h) if h > 0.0 && h.is_finite() => NeighbourRule::FixedRadius { h },
            Support::Spacings(k) if k > 0.0 && k.is_finite() => {
                NeighbourRule::FixedRadius { h: k * spacing }
            }
            Support::Adaptive { factor, h_factor } if factor > 1.0 && h_factor > 1.0 => {
                NeighbourRule::Adaptive { factor, h_factor }
            }
            s => {
                return Err(invalid(
                    "support",
                    format!("{s:?}: radii and factors must be positive (factors > 1)"),
                ))
            }
        };
        let nl = NeighbourLists::build(&x0, rule);
        let cg =
            CorrectedGradients::build_with_order(&x0, &vol, &nl, params.kernel, params.gradient)?;
        let (hg, hg_scale) = pair_weights(&nl, &cg, &vol, &modulus, params.hourglass);
        let hg_on = params.hourglass > 0.0;
        let mut model = Model {
            x0: x0.clone(),
            vol,
            quad,
            mass,
            nl,
            cg,
            hg,
            hg_scale,
            hg_on,
            groups,
            b_tr: Vec::new(),
            hg_moments: Default::default(),
            om_tr: Vec::new(),
        };

        // Kinematics.
        let mut kin = vec![Kinematic::Free; n];
        for r in &boundary.fixed {
            let sel = r.select(&x0);
            if sel.is_empty() {
                return Err(SphError::EmptyRegion {
                    name: format!("fixed {r:?}"),
                });
            }
            for i in sel {
                kin[i] = Kinematic::Fixed;
            }
        }
        if !params.fixed_energy {
            for i in 0..n {
                if kin[i] == Kinematic::Fixed {
                    model.quad[i] = 0.0;
                    for p in model.nl.pairs(i) {
                        model.hg[p] = 0.0;
                    }
                    if let Some(c) = model.hg_scale.get_mut(i) {
                        *c = 0.0;
                    }
                }
            }
        }
        model.prepare();
        for (k, p) in boundary.prescribed.iter().enumerate() {
            let sel = p.region.select(&x0);
            if sel.is_empty() {
                return Err(SphError::EmptyRegion {
                    name: format!("prescribed {:?}", p.region),
                });
            }
            for i in sel {
                kin[i] = Kinematic::Prescribed(k as u32);
            }
        }
        let mut loads = Vec::new();
        for l in &boundary.loads {
            let sel = l.region.select(&x0);
            if sel.is_empty() {
                return Err(SphError::EmptyRegion {
                    name: format!("load {:?}", l.region),
                });
            }
            let total: f64 = sel.iter().map(|&i| model.vol[i]).sum();
            let share = sel.iter().map(|&i| model.vol[i] / total).collect();
            loads.push((sel, share, l.clone()));
        }
        let mut probes = Vec::new();
        for p in &boundary.probes {
            let sel = p.region.select(&x0);
            if sel.is_empty() {
                return Err(SphError::EmptyRegion {
                    name: format!("probe `{}`", p.name),
                });
            }
            probes.push((p.name.clone(), sel));
        }

        // Initial state.
        let mut x = x0.clone();
        let mut v = vec![Vec3::zeros(); n];
        for (b, g) in bodies.iter().zip(&model.groups) {
            for i in g.range.clone() {
                if kin[i] == Kinematic::Fixed {
                    continue;
                }
                v[i] = Vec3::from(b.velocity);
                if let Some((w, c)) = b.angular_velocity {
                    v[i] += Vec3::from(w).cross(&(x0[i] - Vec3::from(c)));
                }
                if let Some((f0, anchor)) = b.initial_deformation {
                    let f0 = Mat3::from_fn(|r, c| f0[r][c]);
                    let a = Vec3::from(anchor);
                    x[i] = a + f0 * (x0[i] - a);
                }
            }
        }
        if let Some((comp, axis, amp, len, pow)) = boundary.velocity_profile {
            if comp > 2 || axis > 2 || !(len > 0.0) {
                return Err(invalid(
                    "velocity_profile",
                    "component and axis in 0..3, length > 0".into(),
                ));
            }
            for i in 0..n {
                if kin[i] != Kinematic::Fixed {
                    v[i][comp] += amp * (x0[i][axis] / len).max(0.0).powf(pow);
                }
            }
        }
        let any_plastic = model.groups.iter().any(|g| g.plastic);
        let plastic = any_plastic.then(|| Plastic {
            fp_inv: vec![Mat3::identity(); n],
            state: vec![PlasticState::default(); n],
        });
        let hg_factor = (1.0 + params.hourglass).sqrt();
        if params.integrator.is_implicit() {
            if let Some(g) = model.groups.iter().find(|g| g.material.history().is_some()) {
                return Err(invalid(
                    "integrator",
                    format!(
                        "material `{}` has a history (per-particle state: Maxwell branches, \
                         UMAT state variables), which only the explicit integrator \
                         (symplectic Euler) advances",
                        g.name
                    ),
                ));
            }
        }
        let implicit = if params.integrator.is_implicit() {
            Some(ImplicitState::new(&model, &kin, &params.newton)?)
        } else {
            None
        };
        let mut s = Self {
            params,
            model,
            x,
            v,
            a: vec![Vec3::zeros(); n],
            fields: Fields::new(n),
            plastic,
            history: None,
            kin,
            prescribed: boundary.prescribed.clone(),
            loads,
            probes,
            colliders: boundary.colliders.clone(),
            collider_force: vec![Vec3::zeros(); boundary.colliders.len()],
            f_ext: vec![Vec3::zeros(); n],
            time: 0.0,
            time_next: 0.0,
            spacing: min_spacing,
            wave_speed: wave * hg_factor,
            forces_valid: false,
            implicit,
            stats: StepStats::default(),
        };
        s.model.deformation(&s.x, s.plastic.as_ref(), &mut s.fields);
        s.history = History::new(&s.model.groups, &s.fields.f);
        s.refresh_forces();
        if s.params.integrator == Integrator::Newmark {
            // a0 = M⁻¹ f(x0) for the first Newmark step.
            s.external_forces(0.0);
            for i in 0..n {
                s.a[i] = if s.kin[i] == Kinematic::Free {
                    (s.fields.force[i] + s.f_ext[i]) / s.model.mass[i] - s.v[i] * s.params.damping
                } else {
                    Vec3::zeros()
                };
            }
        }
        Ok(s)
    }

    /// Solver knobs.
    pub fn params(&self) -> &SphParams {
        &self.params
    }

    /// Current positions, m.
    pub fn positions(&self) -> &[Vec3<f64>] {
        &self.x
    }

    /// Current velocities, m/s.
    pub fn velocities(&self) -> &[Vec3<f64>] {
        &self.v
    }

    /// Rest positions, m.
    pub fn rest_positions(&self) -> &[Vec3<f64>] {
        &self.model.x0
    }

    /// Quadrature weights of the elastic energy, m³ (the volumes unless corrected).
    pub fn quadrature_weights(&self) -> &[f64] {
        &self.model.quad
    }

    /// Rest volumes, m³.
    pub fn volumes(&self) -> &[f64] {
        &self.model.vol
    }

    /// Masses, kg.
    pub fn masses(&self) -> &[f64] {
        &self.model.mass
    }

    /// The internal forces at the current state, N.
    pub fn internal_forces(&self) -> &[Vec3<f64>] {
        &self.fields.force
    }

    /// Total deformation gradients at the current state.
    pub fn deformation_gradients(&self) -> &[Mat3<f64>] {
        &self.fields.f
    }

    /// Elastic deformation gradients at the current state.
    pub fn elastic_deformation_gradients(&self) -> &[Mat3<f64>] {
        &self.fields.fe
    }

    /// Plastic states (None for purely elastic scenes).
    pub fn plastic_states(&self) -> Option<&[PlasticState<f64>]> {
        self.plastic.as_ref().map(|p| &p.state[..])
    }

    /// Neighbour lists.
    pub fn neighbours(&self) -> &NeighbourLists {
        &self.model.nl
    }

    /// The implicit integrators' system (sizes of the matrix and factor), `None` for the
    /// explicit one.
    pub fn implicit_state(&self) -> Option<&ImplicitState> {
        self.implicit.as_ref()
    }

    /// Counters of the last step.
    pub fn stats(&self) -> StepStats {
        self.stats
    }

    /// Median rest spacing... the smallest closest-neighbour distance, m.
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Sets all positions (m) and recomputes the forces (for tests and studies).
    pub fn set_positions(&mut self, x: &[Vec3<f64>]) -> Result<(), SphError> {
        if x.len() != self.x.len() {
            return Err(SphError::Invalid {
                name: "positions".into(),
                problem: format!("{} given for {} particles", x.len(), self.x.len()),
            });
        }
        self.x.copy_from_slice(x);
        self.forces_valid = false;
        self.refresh_forces();
        Ok(())
    }

    /// Energies: (elastic Σ V Ψ, hourglass) at the current state, J.
    pub fn energies(&self) -> (f64, f64) {
        self.model
            .energy(&self.x, self.history.as_ref(), &self.fields)
    }

    /// RMS over all pairs of the relative pair error |ε_ij| / |X_ij|, ε_ij = F_i X_ij − x_ij
    /// (Ganzenmüller 2015): the non-affine part of the motion that the corrected gradient
    /// does not see, i.e. the amplitude of the zero-energy (hourglass) modes.
    pub fn hourglass_measure(&self) -> f64 {
        let m = &self.model;
        let (x, f) = (&self.x, &self.fields.f);
        let (mut sum, mut n) = (0.0, 0usize);
        for i in 0..m.nl.len() {
            for p in m.nl.pairs(i) {
                let j = m.nl.index[p] as usize;
                let xr = m.cg.xr[p];
                let e = crate::kugelstadt2021_hourglass::error_vector(&f[i], &xr, &x[i], &x[j]);
                sum += e.norm_squared() / xr.norm_squared();
                n += 1;
            }
        }
        (sum / n.max(1) as f64).sqrt()
    }

    /// Total elastic + hourglass energy of positions `x` (same plastic state), J.
    pub fn energy_at(&self, x: &[Vec3<f64>]) -> f64 {
        let mut f = self.fields.clone();
        self.model.deformation(x, self.plastic.as_ref(), &mut f);
        let (a, b) = self.model.energy(x, self.history.as_ref(), &f);
        a + b
    }

    pub(crate) fn refresh_forces(&mut self) {
        self.model
            .deformation(&self.x, self.plastic.as_ref(), &mut self.fields);
        self.model.forces(
            &self.x,
            self.plastic.as_ref(),
            self.history.as_ref(),
            &mut self.fields,
        );
        self.forces_valid = true;
    }

    /// External forces (gravity + loads) at time t into `f_ext`.
    pub(crate) fn external_forces(&mut self, t: f64) {
        let g = Vec3::from(self.params.gravity);
        for (fe, m) in self.f_ext.iter_mut().zip(&self.model.mass) {
            *fe = g * *m;
        }
        for (sel, share, l) in &self.loads {
            if t < l.release_time {
                let f = Vec3::from(l.force);
                for (&i, &s) in sel.iter().zip(share) {
                    self.f_ext[i] += f * s;
                }
            }
        }
    }

    /// Adds penalty contact forces (explicit steps) to `f_ext` and the collider totals.
    fn add_penalty_forces(&mut self) {
        for (f, i, _, _) in self.record_penalty_forces() {
            self.f_ext[i] += f;
        }
    }

    /// Sets each collider's reported force to the sum of its penalty forces on the body
    /// at the current positions, and returns the penalty terms
    /// ([`PenaltyContact::terms`]; nothing without penalty contact or colliders).
    fn record_penalty_forces(&mut self) -> Vec<PenaltyTerm> {
        if self.params.contact != Contact::Penalty || self.colliders.is_empty() {
            return Vec::new();
        }
        self.collider_force
            .iter_mut()
            .for_each(|f| *f = Vec3::zeros());
        let terms = self.penalty().terms(&self.x);
        for (f, _, _, c) in &terms {
            self.collider_force[*c] += *f;
        }
        terms
    }

    /// The implicit system with the model and the fields at the current positions (the
    /// assembly's tests).
    #[cfg(test)]
    pub(crate) fn implicit_parts(&mut self) -> Option<(&mut ImplicitState, &Model, &Fields)> {
        let st = self.implicit.as_mut()?;
        Some((st, &self.model, &self.fields))
    }

    /// The colliders as penalty contact at the end of the step being taken.
    fn penalty(&self) -> PenaltyContact<'_> {
        PenaltyContact::new(
            &self.params,
            &self.model,
            self.spacing,
            &self.colliders,
            &self.kin,
            self.time_next,
        )
    }

    /// One implicit step of `dt`: the integrator's prediction, the minimisation of the
    /// incremental potential ([`implicit::solve`]), the velocity update, then the
    /// plastic return and the colliders.
    fn step_implicit(&mut self, dt: f64) -> Result<(), StepError> {
        let mut st = self
            .implicit
            .take()
            .ok_or_else(|| StepError::NoConvergence("implicit state missing".into()))?;
        let r = self.step_implicit_with(&mut st, dt);
        self.implicit = Some(st);
        r
    }

    fn step_implicit_with(&mut self, st: &mut ImplicitState, dt: f64) -> Result<(), StepError> {
        use implicit::integrator;
        let integ = self.params.integrator;
        let (w, cd) = integrator::weights(integ, dt, self.params.damping);
        let t = self.time;
        self.time_next = t + dt;
        integrator::predict(st, integ, dt, &self.x, &self.v, &self.a);
        self.apply_kinematics(t, dt);
        self.external_forces(t + dt);
        integrator::initial_guess(
            st,
            integ,
            &self.params.newton,
            dt,
            &mut self.x,
            &self.v,
            &self.a,
        );
        let contact = PenaltyContact::new(
            &self.params,
            &self.model,
            self.spacing,
            &self.colliders,
            &self.kin,
            self.time_next,
        );
        let mut problem = Problem {
            model: &self.model,
            newton: &self.params.newton,
            integrator: integ,
            x: &mut self.x,
            fields: &mut self.fields,
            plastic: self.plastic.as_ref(),
            f_ext: &self.f_ext,
            contact,
        };
        let stats = implicit::solve(&mut problem, st, w, cd)?;
        self.stats.newton = stats;
        self.stats.total_newton_iterations += stats.iterations as u64;
        let newton = &self.params.newton;
        if !stats.converged && newton.fail_on_no_convergence {
            let msg = format!(
                "Newton: relative residual {:.3e} after {} iterations (tolerance {:.1e})",
                stats.relative_residual, stats.iterations, newton.tolerance
            );
            integrator::restore(st, &mut self.x);
            self.refresh_forces();
            return Err(StepError::NoConvergence(msg));
        }
        integrator::finish(st, integ, dt, w, &self.x, &mut self.v, &mut self.a);
        if let Some(pl) = self.plastic.as_mut() {
            self.stats.plastic_flowed = self.model.plastic_return(&mut self.fields, pl);
            self.model
                .forces(&self.x, self.plastic.as_ref(), None, &mut self.fields);
        }
        // The colliders' reported forces at the end of the step.
        self.record_penalty_forces();
        // Projection colliders act after the solve too.
        if self.params.contact == Contact::Projection && !self.colliders.is_empty() {
            self.project_colliders(t + dt, dt);
            self.refresh_forces();
        }
        self.forces_valid = true;
        Ok(())
    }

    /// Velocity of a prescribed region at time t, m/s.
    pub(crate) fn prescribed_velocity(&self, k: u32, t: f64) -> Vec3<f64> {
        let p = &self.prescribed[k as usize];
        if t >= p.start && t < p.stop {
            Vec3::from(p.velocity)
        } else {
            Vec3::zeros()
        }
    }

    /// Moves fixed and prescribed particles over [t, t + dt] (velocity at mid-step).
    pub(crate) fn apply_kinematics(&mut self, t: f64, dt: f64) {
        for i in 0..self.x.len() {
            match self.kin[i] {
                Kinematic::Free => {}
                Kinematic::Fixed => {
                    self.x[i] = self.model.x0[i];
                    self.v[i] = Vec3::zeros();
                }
                Kinematic::Prescribed(k) => {
                    let v = self.prescribed_velocity(k, t + 0.5 * dt);
                    self.x[i] += v * dt;
                    self.v[i] = v;
                }
            }
        }
    }

    /// Projection contact with the colliders at time t (after the position update):
    /// a particle inside is moved to the surface along the normal and its velocity
    /// projected by the collider's boundary rule.
    pub(crate) fn project_colliders(&mut self, t: f64, dt: f64) {
        if self.params.contact != Contact::Projection {
            return;
        }
        for (col, cf) in self.colliders.iter().zip(self.collider_force.iter_mut()) {
            *cf = Vec3::zeros();
            let state = col.state(t);
            for i in 0..self.x.len() {
                if self.kin[i] != Kinematic::Free {
                    continue;
                }
                if let Some(c) = state.contact(&self.x[i]) {
                    let v_old = self.v[i];
                    self.x[i] -= c.normal * c.distance;
                    self.v[i] = state.project(&self.v[i], &c);
                    if dt > 0.0 {
                        *cf += (self.v[i] - v_old) * (self.model.mass[i] / dt);
                    }
                }
            }
        }
    }

    fn check_state(&self) -> Result<(), StepError> {
        let bad = self
            .x
            .par_iter()
            .zip(self.v.par_iter())
            .position_first(|(x, v)| {
                !(x.iter().all(|a| a.is_finite()) && v.iter().all(|a| a.is_finite()))
            });
        if let Some(i) = bad {
            return Err(StepError::NonFinite {
                particle: i,
                material: self.material_of(i).to_string(),
                position: [self.model.x0[i].x, self.model.x0[i].y, self.model.x0[i].z],
            });
        }
        for g in &self.model.groups {
            if g.material.invertible() {
                continue;
            }
            if let Some(i) = g
                .range
                .clone()
                .find(|&i| self.fields.fe[i].determinant() <= 0.0)
            {
                return Err(StepError::Inverted {
                    particle: i,
                    material: g.name.clone(),
                    jacobian: self.fields.fe[i].determinant(),
                    position: [self.x[i].x, self.x[i].y, self.x[i].z],
                });
            }
        }
        Ok(())
    }

    /// The first failure a law recorded (a plugin call that panicked or returned NaN),
    /// located at the first particle of its group whose state is not finite (else the
    /// group's first particle).
    fn material_failure(&self) -> Option<StepError> {
        let g = self.model.groups.iter();
        let (g, why) = g
            .clone()
            .find_map(|g| Some((g, g.material.take_error()?)))?;
        let finite = |i: usize| {
            self.x[i]
                .iter()
                .chain(self.v[i].iter())
                .chain(self.fields.fe[i].iter())
                .all(|a| a.is_finite())
        };
        let particle = g
            .range
            .clone()
            .find(|&i| !finite(i))
            .unwrap_or(g.range.start);
        Some(StepError::MaterialFailed {
            particle,
            material: g.name.clone(),
            why: why.to_string(),
        })
    }

    fn material_of(&self, i: usize) -> &str {
        self.model
            .groups
            .iter()
            .find(|g| g.range.contains(&i))
            .map_or("?", |g| g.name.as_str())
    }

    /// One explicit symplectic Euler step.
    fn step_explicit(&mut self, dt: f64) {
        if !self.forces_valid {
            self.refresh_forces();
        }
        let t = self.time;
        self.time_next = t + dt;
        self.external_forces(t);
        self.add_penalty_forces();
        let damp = 1.0 / (1.0 + self.params.damping * dt);
        let (x, v) = (&mut self.x, &mut self.v);
        let (f, fe, m, kin) = (&self.fields.force, &self.f_ext, &self.model.mass, &self.kin);
        x.par_iter_mut()
            .zip(v.par_iter_mut())
            .enumerate()
            .with_min_len(512)
            .for_each(|(i, (x, v))| {
                if kin[i] == Kinematic::Free {
                    *v = (*v + (f[i] + fe[i]) * (dt / m[i])) * damp;
                    *x += *v * dt;
                }
            });
        self.apply_kinematics(t, dt);
        self.project_colliders(t + dt, dt);
        self.model
            .deformation(&self.x, self.plastic.as_ref(), &mut self.fields);
        if let Some(pl) = self.plastic.as_mut() {
            self.stats.plastic_flowed = self.model.plastic_return(&mut self.fields, pl);
        }
        if let Some(h) = self.history.as_mut() {
            let inc = Increment {
                time: t,
                dt,
                number: self.stats.steps + 1,
            };
            h.advance(&self.model.groups, &self.fields.f, &inc);
        }
        self.model.forces(
            &self.x,
            self.plastic.as_ref(),
            self.history.as_ref(),
            &mut self.fields,
        );
        self.forces_valid = true;
    }
}

impl Solver for SphSolver {
    fn particle_count(&self) -> usize {
        self.x.len()
    }

    fn step_count(&self) -> Option<u64> {
        Some(self.stats.steps)
    }

    fn save_state(&self, out: &mut Vec<u8>) -> bool {
        SphSolver::save_state(self, out)
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        SphSolver::restore_state(self, bytes)
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn stable_dt(&self) -> f64 {
        if self.params.integrator.is_implicit() {
            return f64::INFINITY;
        }
        let vmax = self.v.par_iter().map(|v| v.norm()).reduce(|| 0.0, f64::max);
        self.params.cfl * self.spacing / (self.wave_speed + vmax)
    }

    fn step(&mut self, dt: f64) -> Result<(), StepError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(StepError::Unstable {
                dt,
                limit: self.stable_dt(),
                why: "dt must be positive and finite".into(),
            });
        }
        if !self.params.integrator.is_implicit() {
            let limit = self.stable_dt();
            if dt > 2.5 * limit {
                return Err(StepError::Unstable {
                    dt,
                    limit,
                    why: format!(
                        "explicit SPH CFL: {} × spacing {:.3e} m / (wave speed {:.3e} m/s + |v|max)",
                        self.params.cfl, self.spacing, self.wave_speed
                    ),
                });
            }
            self.step_explicit(dt);
        } else {
            let solved = self.step_implicit(dt);
            // A law that failed inside the solve is the cause of a failed solve.
            if let Some(e) = self.material_failure() {
                self.time += dt;
                return Err(e);
            }
            solved?;
        }
        self.time += dt;
        self.stats.steps += 1;
        // A law that failed (a plugin: its outputs were set to NaN) stops the step with
        // its own message; the time has moved, so the driver writes no frame of it.
        if let Some(e) = self.material_failure() {
            return Err(e);
        }
        self.check_state()
    }

    fn diagnostics(&self) -> Diagnostics {
        let mut d = Diagnostics::default();
        let g = Vec3::from(self.params.gravity);
        let mut mom = Vec3::zeros();
        let mut ang = Vec3::zeros();
        let mut com = Vec3::zeros();
        let mut mt = 0.0;
        for i in 0..self.x.len() {
            let m = self.model.mass[i];
            d.kinetic_energy += 0.5 * m * self.v[i].norm_squared();
            d.potential_energy -= m * g.dot(&self.x[i]);
            mom += self.v[i] * m;
            ang += self.x[i].cross(&self.v[i]) * m;
            com += self.x[i] * m;
            mt += m;
        }
        let (e, h) = self.energies();
        d.elastic_energy = e + h;
        d.momentum = mom.into();
        d.angular_momentum = ang.into();
        d.center_of_mass = (com / mt).into();
        d.min_jacobian = self
            .fields
            .f
            .iter()
            .map(|f| f.determinant())
            .fold(f64::INFINITY, f64::min);
        d
    }

    fn collider_wrenches(&self, out: &mut Vec<Wrench>) {
        out.clear();
        for f in &self.collider_force {
            out.push(Wrench {
                force: (*f).into(),
                torque: [0.0; 3],
            });
        }
    }

    fn probe_readings(&self, out: &mut Vec<ProbeReading>) {
        out.clear();
        for (_, sel) in &self.probes {
            let mut r = ProbeReading::default();
            let mut pos = Vec3::zeros();
            let mut vel = Vec3::zeros();
            let mut force = Vec3::zeros();
            for &i in sel {
                pos += self.x[i];
                vel += self.v[i];
                force += self.fields.force[i] + self.f_ext[i];
            }
            let k = sel.len() as f64;
            r.position = (pos / k).into();
            r.velocity = (vel / k).into();
            r.force = force.into();
            out.push(r);
        }
    }

    fn frame(&self, frame: &mut FrameData) {
        frame.clear();
        for g in &self.model.groups {
            for i in g.range.clone() {
                frame.position.push(self.x[i].into());
                frame.velocity.push(self.v[i].into());
                frame.jacobian.push(self.fields.f[i].determinant());
                let fe = self.fields.fe[i];
                let j = fe.determinant();
                let sigma = self.fields.p[i] * fe.transpose() / j;
                let dev = sigma - Mat3::identity() * (sigma.trace() / 3.0);
                frame
                    .von_mises
                    .push((1.5 * dev.component_mul(&dev).sum()).sqrt());
                let history = g.material.history().zip(self.history.as_ref());
                frame.plastic_strain.push(match history {
                    Some((law, h)) => law.plastic_strain(h.row(law, i)).unwrap_or(0.0),
                    None => self
                        .plastic
                        .as_ref()
                        .map_or(0.0, |p| p.state[i].plastic_strain),
                });
                frame.material_id.push(g.material_id);
                frame.stress.push(row_major(&sigma));
                frame.deformation_gradient.push(row_major(&fe));
                // SPH keeps its particles in the order they were sampled.
                frame.id.push(i as u32);
            }
        }
    }
}
