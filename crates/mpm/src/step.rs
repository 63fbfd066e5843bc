//! One step of [`MpmSolver`]: the phases in the order of `reference.rs` (the plain-loop
//! step it is tested against), each in its own file, called from [`MpmSolver::step_impl`]
//! on one screen. The helpers below only gather what a phase needs from the solver, time
//! it ([`PhaseClock`]) and reduce its per-chunk wrench partials in a fixed order.

use deform_core::solver::{StepError, Wrench};
use deform_core::{Real, Vec3};

use crate::g2p::{g2p, G2pResult, G2pSetup};
use crate::grid_update::{grid_update, Walls};
use crate::history::history_pass;
use crate::kernel::Stencil;
use crate::p2g::{p2g, Ctx};
use crate::params::ToolContact;
use crate::particles::Particles;
use crate::plastic::plastic_pass;
use crate::solver::MpmSolver;

/// Wall-clock laps of the phases, added into [`crate::PhaseTimes`].
struct PhaseClock(std::time::Instant);

impl PhaseClock {
    fn start() -> Self {
        Self(std::time::Instant::now())
    }

    /// Adds the seconds since the last lap into `into`.
    fn lap(&mut self, into: &mut f64) {
        let now = std::time::Instant::now();
        *into += (now - self.0).as_secs_f64();
        self.0 = now;
    }
}

impl<T: Real> MpmSolver<T> {
    /// One step of `dt` seconds (`reference.rs` is the same step as plain loops; the
    /// crate documentation lists the phases).
    pub(crate) fn step_impl<K: Stencil, const AUX: usize>(
        &mut self,
        dt: f64,
    ) -> Result<(), StepError> {
        let ctx = self.ctx::<K>(dt);
        let t_end = self.time + dt;
        self.probes_before();
        let mut clock = PhaseClock::start();

        self.bin::<K, AUX>(&ctx);
        clock.lap(&mut self.timings.bin);

        self.colliders_at(t_end);
        self.contact_normal_impulses(dt);
        let pre = self.pre.stress_at(self.steps);
        p2g::<T, K, AUX>(&mut self.grid, &self.parts, &self.materials, pre, &ctx);
        self.contact_scatter::<K>(&ctx);
        clock.lap(&mut self.timings.p2g);

        self.grid_phase(&ctx);
        clock.lap(&mut self.timings.grid_update);

        self.reduce_wrenches();
        let res = self.g2p_phase::<K, AUX>(&ctx, dt);
        clock.lap(&mut self.timings.g2p);

        self.plastic_and_history(dt);
        clock.lap(&mut self.timings.plastic);

        self.timings.steps += 1;
        self.time = t_end;
        self.steps += 1;
        self.vmax = res.vmax.to_f64();
        self.update_wave_speed();
        clock.lap(&mut self.timings.cfl);

        self.probes_after(dt);
        self.step_outcome(&res)
    }

    /// The step constants of the phases.
    fn ctx<K: Stencil>(&self, dt: f64) -> Ctx<T> {
        let p = &self.params;
        Ctx {
            origin: Vec3::from(p.domain_min).map(T::lit),
            dx: T::lit(p.dx),
            inv_dx: T::lit(1.0 / p.dx),
            dt: T::lit(dt),
            d_inv: T::lit(K::D_INV_DX2 / (p.dx * p.dx)),
        }
    }

    /// Bins the particles by block (and clears the grid, with the FLIP record for
    /// `AUX > 0`); every `sort_every` steps also re-orders them.
    fn bin<K: Stencil, const AUX: usize>(&mut self, ctx: &Ctx<T>) {
        self.grid
            .bin::<K>(&self.parts.x, &ctx.origin, ctx.inv_dx, AUX > 0);
        if self.steps % self.params.sort_every as u64 == 0 {
            self.parts.permute(&self.grid.order);
            self.pre.permute(&self.grid.order);
            for (k, o) in self.grid.order.iter_mut().enumerate() {
                *o = k as u32;
            }
        }
    }

    /// The colliders' states at the end of the step (where the grid and particle
    /// conditions evaluate them).
    fn colliders_at(&mut self, t_end: f64) {
        self.collider_states.clear();
        self.collider_states
            .extend(self.colliders.iter().map(|c| c.state(t_end)));
    }

    fn particle_contact(&self) -> bool {
        self.params.tool_contact == ToolContact::Particle
    }

    /// `particle_contact.rs` step 1: the normal impulses on the particles, before P2G.
    fn contact_normal_impulses(&mut self, dt: f64) {
        self.contact_wrenches.clear();
        self.contact_wrenches
            .resize(self.colliders.len(), Wrench::default());
        if self.particle_contact() {
            crate::particle_contact::normal_pass(
                &mut self.parts,
                &self.collider_states,
                dt,
                self.params.dx,
                &self.contact_stiffness,
                &mut self.touch,
                &mut self.pushout_partials,
                &mut self.contact_wrenches,
            );
        }
    }

    /// `particle_contact.rs` step 2a: the normal impulses spread onto the nodes.
    fn contact_scatter<K: Stencil>(&mut self, ctx: &Ctx<T>) {
        if self.particle_contact() {
            crate::particle_contact::scatter::<T, K>(
                &self.grid,
                &self.parts,
                &self.touch,
                &ctx.origin,
                ctx.inv_dx,
                &mut self.node_touch,
            );
        } else {
            self.node_touch.clear();
        }
    }

    /// Grid velocities, gravity, domain walls, colliders (`grid_update.rs`).
    fn grid_phase(&mut self, ctx: &Ctx<T>) {
        let p = &self.params;
        let walls = Walls {
            kind: p.wall,
            t: p.wall_nodes(),
            n: p.cells(),
            friction: p.wall_friction,
        };
        let gravity = Vec3::from(p.gravity).map(T::lit);
        grid_update(
            &mut self.grid,
            ctx,
            &gravity,
            &walls,
            &self.collider_states,
            &self.node_touch,
            p.domain_min,
            p.dx,
            &mut self.partials,
        );
    }

    /// The colliders' (and the walls') wrenches of this step: the grid update's
    /// per-chunk partials summed in chunk order, then the particle contact's normal
    /// impulses (the push-out adds its own after G2P).
    fn reduce_wrenches(&mut self) {
        let nc = self.colliders.len() + 1;
        let targets = self
            .wrenches
            .iter_mut()
            .chain(std::iter::once(&mut self.wall_wrench));
        for (ci, w) in targets.enumerate() {
            let mut sum = [0.0f64; 6];
            for part in self.partials.chunks_exact(nc) {
                for d in 0..6 {
                    sum[d] += part[ci][d];
                }
            }
            *w = Wrench {
                force: [sum[0], sum[1], sum[2]],
                torque: [sum[3], sum[4], sum[5]],
            };
        }
        if self.particle_contact() {
            for (w, c) in self.wrenches.iter_mut().zip(&self.contact_wrenches) {
                for d in 0..3 {
                    w.force[d] += c.force[d];
                    w.torque[d] += c.torque[d];
                }
            }
        }
    }

    /// G2P (`g2p.rs`), then the push-out of particles inside moving tools.
    fn g2p_phase<K: Stencil, const AUX: usize>(&mut self, ctx: &Ctx<T>, dt: f64) -> G2pResult<T> {
        let p = &self.params;
        let setup = G2pSetup {
            ctx: *ctx,
            flip_ratio: T::lit(p.flip_ratio),
            invertible: &self.invertible,
            lo: Vec3::from(p.domain_min).map(T::lit),
            hi: Vec3::from(p.domain_max).map(T::lit),
        };
        let res = g2p::<T, K, AUX>(&self.grid, &mut self.parts, &setup);
        if p.particle_pushout {
            let depth = if self.particle_contact() {
                0.25 * p.dx
            } else {
                0.0
            };
            crate::pushout::push_out(
                &mut self.parts,
                &self.colliders,
                &self.collider_states,
                dt,
                p.dx,
                depth,
                &mut self.pushout_partials,
                &mut self.wrenches,
            );
        }
        res
    }

    /// The plastic return (`plastic.rs`) with, once the diagnostics are read, τ and Ψ
    /// of the new state (`energy.rs`, in the same chunks), then the history update of
    /// laws with a history (`history.rs`; their particles are not in the τ and Ψ pass).
    fn plastic_and_history(&mut self, dt: f64) {
        let parts = &mut self.parts;
        let mut pre = self.pre.begin(parts.len());
        let with_pre = pre.is_some();
        self.flowed = if self.any_plastic {
            plastic_pass(
                &mut parts.f,
                &mut parts.plastic,
                &parts.material,
                &self.materials,
                &self.plastic,
                pre.take(),
            )
        } else {
            0
        };
        if let Some(out) = pre {
            crate::energy::fill(out, &parts.f, &parts.material, &self.materials);
        }
        if with_pre {
            // They hold the state the step leaves (its count after the increment).
            self.pre.finish(self.steps + 1);
        }
        if self.any_history {
            let inc = deform_core::material::Increment {
                time: self.time,
                dt,
                number: self.steps + 1,
            };
            history_pass(&mut self.parts, &self.materials, &inc);
        }
    }

    fn probes_before(&mut self) {
        for pr in &mut self.probes {
            pr.momentum_before = probe_momentum(&self.parts, &pr.ids);
        }
    }

    /// Each probe's force: its particles' momentum change over the step / dt.
    fn probes_after(&mut self, dt: f64) {
        for pr in &mut self.probes {
            let after = probe_momentum(&self.parts, &pr.ids);
            pr.force = std::array::from_fn(|d| (after[d] - pr.momentum_before[d]) / dt);
        }
    }

    /// A law that failed (a plugin) stops the step with its own message, even where its
    /// failure left no non-finite velocity for the G2P check (a failed plastic return
    /// sets only Fe to NaN): no frame of this state is written. Else G2P's flagged
    /// particle, if any, is classified.
    fn step_outcome(&self, res: &G2pResult<T>) -> Result<(), StepError> {
        if let Some(e) = self.material_failure() {
            return Err(e);
        }
        match res.bad {
            None => Ok(()),
            Some(slot) => Err(self.classify(slot)),
        }
    }
}

/// The momentum of a probe's particles, kg m/s.
pub(crate) fn probe_momentum<T: Real>(parts: &Particles<T>, ids: &[u32]) -> [f64; 3] {
    let mut p = [0.0; 3];
    for &id in ids {
        let s = parts.slot_of[id as usize] as usize;
        let m = parts.mass[s].to_f64();
        for d in 0..3 {
            p[d] += m * parts.v[s][d].to_f64();
        }
    }
    p
}
