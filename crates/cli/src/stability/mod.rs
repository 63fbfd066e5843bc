//! Failure classification of a simulation run (`docs/stability.md`).
//!
//! Given the solver diagnostics over time ([`Diagnostics`]) and particle frames
//! ([`FrameData`]), these pure functions say whether and how a run failed:
//!
//! | kind | criterion |
//! |---|---|
//! | [`FailureKind::NonFinite`] | a diagnostic or a particle position/velocity is NaN or ±∞ |
//! | [`FailureKind::Inversion`] | det F ≤ 0 somewhere, for materials that are not invertible |
//! | [`FailureKind::EnergyBlowUp`] | E(t) − E(0) − W_ext(t) > (k − 1) · S(t) (below) |
//! | [`FailureKind::ParticleEscape`] | a particle outside the given box, or farther than a given distance from where it started |
//! | [`FailureKind::NumericalFracture`] | the number of connected components of the particle neighbour graph (edges between particles closer than `c × h`, h the rest spacing) differs from its value at t = 0 |
//! | [`FailureKind::TimeStep`], [`FailureKind::NoConvergence`] | the solver refused the step ([`StepError::Unstable`], [`StepError::NoConvergence`]) |
//!
//! **Energy.** E = kinetic + elastic + gravitational potential (the solver's
//! [`Diagnostics`]); W_ext is the work done on the material by colliders and walls up to
//! t, if the caller knows it (0 otherwise: the check is then meant for runs without
//! external work). The scale S(t) = KE(0) + Ψ(0) + |PE(t) − PE(0)| + |W_ext(t)| +
//! `energy_floor` is the energy the run could have legitimately moved around, so with
//! the default factor k = 2 a run fails when it *created* more energy than it had to
//! begin with. Explicit symplectic schemes keep E within a few per cent for stable
//! steps; an unstable step grows it exponentially, so the factor is not delicate.
//!
//! Every function is pure (no solver, no I/O) and `O(N)` in the number of particles.

// `!(j > 0)` is deliberate: a NaN det F counts as inverted.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::collections::HashMap;

use deform_core::solver::{Diagnostics, FrameData, StepError};

mod fracture_watch;
pub use fracture_watch::{FractureWatch, Split, WatchedPieces};

/// Which way a run failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FailureKind {
    /// NaN or infinite state.
    NonFinite,
    /// det F ≤ 0 for a material that cannot handle it.
    Inversion,
    /// The total energy grew beyond the stated factor without external work.
    EnergyBlowUp,
    /// A particle left the domain or flew off.
    ParticleEscape,
    /// The body broke into a different number of pieces (numerical fracture).
    NumericalFracture,
    /// The solver refused the time step (above the stable limit).
    TimeStep,
    /// An implicit solve did not converge.
    NoConvergence,
}

impl FailureKind {
    /// The name used in messages and reports (`non-finite`, `inversion`, …).
    pub fn name(self) -> &'static str {
        match self {
            FailureKind::NonFinite => "non-finite",
            FailureKind::Inversion => "inversion",
            FailureKind::EnergyBlowUp => "energy blow-up",
            FailureKind::ParticleEscape => "particle escape",
            FailureKind::NumericalFracture => "numerical fracture",
            FailureKind::TimeStep => "time step",
            FailureKind::NoConvergence => "no convergence",
        }
    }
}

impl std::fmt::Display for FailureKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A classified failure: its kind, when it was first seen, and a human-readable detail.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// Kind.
    pub kind: FailureKind,
    /// Simulated time of the first observation, s.
    pub time: f64,
    /// What was measured (values, particle index, position).
    pub detail: String,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} at t = {:.6e} s: {}",
            self.kind, self.time, self.detail
        )
    }
}

impl std::error::Error for Failure {}

/// Thresholds of the classification.
#[derive(Clone, Debug, PartialEq)]
pub struct StabilityLimits {
    /// Energy factor k (> 1): blow-up when the energy created exceeds (k − 1) S.
    /// Default 2.
    pub energy_factor: f64,
    /// Added to the energy scale S, J, so a run starting at rest with no energy is not
    /// judged on round-off. Default 1e-12 J.
    pub energy_floor: f64,
    /// Whether det F ≤ 0 is allowed (every material of the run is invertible).
    /// Default false.
    pub allow_inversion: bool,
    /// Particles must stay inside this box (min, max corners, m), if given.
    pub domain: Option<([f64; 3], [f64; 3])>,
    /// A particle farther than this from its initial position has escaped, m, if given.
    pub max_displacement: Option<f64>,
    /// Rest spacing h of the particles, m: the neighbour graph joins particles closer
    /// than `connectivity_factor × h`. `None` skips the fracture check.
    pub rest_spacing: Option<f64>,
    /// The factor c of the neighbour radius c h. Default 1.75: the 6 face neighbours
    /// (h) and 12 edge neighbours (1.41 h) of a lattice, with room for 24 % stretch
    /// along an edge diagonal before a link breaks.
    pub connectivity_factor: f64,
}

impl Default for StabilityLimits {
    fn default() -> Self {
        Self {
            energy_factor: 2.0,
            energy_floor: 1e-12,
            allow_inversion: false,
            domain: None,
            max_displacement: None,
            rest_spacing: None,
            connectivity_factor: 1.75,
        }
    }
}

/// Total energy KE + Ψ + PE, J.
pub fn total_energy(d: &Diagnostics) -> f64 {
    d.kinetic_energy + d.elastic_energy + d.potential_energy
}

fn diag_finite(d: &Diagnostics) -> bool {
    [
        d.kinetic_energy,
        d.elastic_energy,
        d.potential_energy,
        d.min_jacobian,
    ]
    .iter()
    .chain(&d.momentum)
    .chain(&d.angular_momentum)
    .chain(&d.center_of_mass)
    .all(|x| x.is_finite())
}

/// Checks one diagnostics sample against the initial one: non-finite values, inversion
/// (`min_jacobian` ≤ 0 unless allowed) and energy blow-up. `external_work` is W_ext
/// done on the material from t = 0 to `time`, J (0 if none).
pub fn check_diagnostics(
    initial: &Diagnostics,
    current: &Diagnostics,
    time: f64,
    external_work: f64,
    limits: &StabilityLimits,
) -> Option<Failure> {
    let fail = |kind, detail: String| Some(Failure { kind, time, detail });
    if !diag_finite(current) || !external_work.is_finite() {
        return fail(
            FailureKind::NonFinite,
            format!("diagnostics not finite: {current:?}"),
        );
    }
    if !limits.allow_inversion && current.min_jacobian <= 0.0 {
        return fail(
            FailureKind::Inversion,
            format!("smallest det F = {:.3e}", current.min_jacobian),
        );
    }
    let e0 = total_energy(initial);
    let e = total_energy(current);
    let scale = initial.kinetic_energy
        + initial.elastic_energy
        + (current.potential_energy - initial.potential_energy).abs()
        + external_work.abs()
        + limits.energy_floor;
    let created = e - e0 - external_work;
    if created > (limits.energy_factor - 1.0) * scale {
        return fail(
            FailureKind::EnergyBlowUp,
            format!(
                "total energy {e:.6e} J from {e0:.6e} J (external work {external_work:.3e} J): created {created:.3e} J > ({} − 1) × scale {scale:.3e} J",
                limits.energy_factor
            ),
        );
    }
    None
}

/// The first failure in a series of (time, diagnostics, external work) samples, the
/// first sample being the initial state.
pub fn classify_history(
    history: &[(f64, Diagnostics, f64)],
    limits: &StabilityLimits,
) -> Option<Failure> {
    let (_, d0, _) = history.first()?;
    history
        .iter()
        .find_map(|(t, d, w)| check_diagnostics(d0, d, *t, *w, limits))
}

/// Calls `f(i, j, d²)` once for every pair i < j of particles closer than `radius`
/// (m), with a hash grid of cell `radius` (O(N) expected). Non-finite positions have
/// no pairs.
fn for_each_pair_within(positions: &[[f64; 3]], radius: f64, mut f: impl FnMut(usize, usize, f64)) {
    if !(radius.is_finite() && radius > 0.0) {
        return;
    }
    let inv = 1.0 / radius;
    let cell = |x: &[f64; 3]| -> Option<[i64; 3]> {
        if x.iter().all(|q| q.is_finite() && (q * inv).abs() < 1e15) {
            Some(std::array::from_fn(|d| (x[d] * inv).floor() as i64))
        } else {
            None
        }
    };
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (i, x) in positions.iter().enumerate() {
        if let Some(c) = cell(x) {
            grid.entry(c).or_default().push(i);
        }
    }
    let r2 = radius * radius;
    for (i, x) in positions.iter().enumerate() {
        let Some(c) = cell(x) else { continue };
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                        continue;
                    };
                    for &j in list {
                        if j <= i {
                            continue;
                        }
                        let y = &positions[j];
                        let d2 = (0..3).map(|d| (x[d] - y[d]).powi(2)).sum::<f64>();
                        if d2 < r2 {
                            f(i, j, d2);
                        }
                    }
                }
            }
        }
    }
}

/// Number of connected components of the graph joining particles closer than
/// `radius` (m). Non-finite positions are isolated vertices. O(N) expected, with a
/// hash grid of cell `radius`.
pub fn connected_components(positions: &[[f64; 3]], radius: f64) -> usize {
    let n = positions.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let mut components = n;
    for_each_pair_within(positions, radius, |i, j, _| {
        let (a, b) = (find(&mut parent, i), find(&mut parent, j));
        if a != b {
            parent[a] = b;
            components -= 1;
        }
    });
    components
}

/// The smallest distance between two particles, m, if some pair is closer than
/// `radius` (`None` otherwise). Particle clumping, the signature of the tensile
/// instability, shows as pairs far closer than the rest spacing.
pub fn min_pair_distance(positions: &[[f64; 3]], radius: f64) -> Option<f64> {
    let mut best: Option<f64> = None;
    for_each_pair_within(positions, radius, |_, _, d2| {
        best = Some(best.map_or(d2, |b| b.min(d2)));
    });
    best.map(f64::sqrt)
}

/// Checks one frame against the initial one: non-finite positions or velocities,
/// inversion (per-particle det F), escape (box, displacement) and numerical fracture
/// (a change of the component count; pass the initial count, e.g. from
/// [`connected_components`] at t = 0, in `initial_components`).
pub fn check_frame(
    initial: &FrameData,
    current: &FrameData,
    initial_components: Option<usize>,
    time: f64,
    limits: &StabilityLimits,
) -> Option<Failure> {
    let fail = |kind, detail: String| Some(Failure { kind, time, detail });
    for (i, (x, v)) in current.position.iter().zip(&current.velocity).enumerate() {
        if !x.iter().chain(v).all(|q| q.is_finite()) {
            return fail(
                FailureKind::NonFinite,
                format!("particle {i}: position {x:?}, velocity {v:?}"),
            );
        }
    }
    if !limits.allow_inversion {
        if let Some((i, j)) = current
            .jacobian
            .iter()
            .enumerate()
            .find(|(_, j)| !(**j > 0.0))
        {
            return fail(
                FailureKind::Inversion,
                format!(
                    "particle {i}: det F = {j:.3e} at {:?}",
                    current.position.get(i)
                ),
            );
        }
    }
    if let Some((lo, hi)) = limits.domain {
        if let Some((i, x)) = current
            .position
            .iter()
            .enumerate()
            .find(|(_, x)| (0..3).any(|d| x[d] < lo[d] || x[d] > hi[d]))
        {
            return fail(
                FailureKind::ParticleEscape,
                format!("particle {i} at {x:?} left the box {lo:?}..{hi:?}"),
            );
        }
    }
    if let Some(max) = limits.max_displacement {
        for (i, (x, x0)) in current.position.iter().zip(&initial.position).enumerate() {
            let d = (0..3).map(|k| (x[k] - x0[k]).powi(2)).sum::<f64>().sqrt();
            if d > max {
                return fail(
                    FailureKind::ParticleEscape,
                    format!("particle {i} moved {d:.3e} m (> {max:.3e} m) to {x:?}"),
                );
            }
        }
    }
    if let (Some(h), Some(n0)) = (limits.rest_spacing, initial_components) {
        let n = connected_components(&current.position, limits.connectivity_factor * h);
        if n != n0 {
            return fail(
                FailureKind::NumericalFracture,
                format!(
                    "{n} connected pieces (neighbour radius {:.3e} m) instead of {n0} at t = 0",
                    limits.connectivity_factor * h
                ),
            );
        }
    }
    None
}

/// The failure a solver's [`StepError`] amounts to, at simulated time `time`.
pub fn classify_step_error(e: &StepError, time: f64) -> Failure {
    let kind = match e {
        StepError::NonFinite { .. } | StepError::MaterialFailed { .. } => FailureKind::NonFinite,
        StepError::Inverted { .. } => FailureKind::Inversion,
        StepError::LeftDomain { .. } => FailureKind::ParticleEscape,
        StepError::Unstable { .. } => FailureKind::TimeStep,
        StepError::NoConvergence(_) => FailureKind::NoConvergence,
    };
    Failure {
        kind,
        time,
        detail: e.to_string(),
    }
}

/// Watches a run step by step: feed it every step's diagnostics (and, now and then, a
/// frame); it keeps the initial state and returns the first failure.
#[derive(Clone, Debug)]
pub struct RunMonitor {
    limits: StabilityLimits,
    initial_diag: Diagnostics,
    initial_frame: FrameData,
    initial_components: Option<usize>,
    /// The first failure seen, if any.
    pub failure: Option<Failure>,
    /// Largest total energy seen, J.
    pub max_energy: f64,
}

impl RunMonitor {
    /// Starts from the initial diagnostics and frame (t = 0).
    pub fn new(limits: StabilityLimits, diag: Diagnostics, frame: FrameData) -> Self {
        let initial_components = limits
            .rest_spacing
            .map(|h| connected_components(&frame.position, limits.connectivity_factor * h));
        Self {
            max_energy: total_energy(&diag),
            limits,
            initial_diag: diag,
            initial_frame: frame,
            initial_components,
            failure: None,
        }
    }

    /// Number of connected pieces at t = 0 (if the fracture check is on).
    pub fn initial_components(&self) -> Option<usize> {
        self.initial_components
    }

    /// Checks one step's diagnostics; returns the first failure (kept).
    pub fn observe(
        &mut self,
        time: f64,
        diag: &Diagnostics,
        external_work: f64,
    ) -> Option<&Failure> {
        if self.failure.is_none() {
            self.max_energy = self.max_energy.max(total_energy(diag));
            self.failure =
                check_diagnostics(&self.initial_diag, diag, time, external_work, &self.limits);
        }
        self.failure.as_ref()
    }

    /// Checks a frame; returns the first failure (kept).
    pub fn observe_frame(&mut self, time: f64, frame: &FrameData) -> Option<&Failure> {
        if self.failure.is_none() {
            self.failure = check_frame(
                &self.initial_frame,
                frame,
                self.initial_components,
                time,
                &self.limits,
            );
        }
        self.failure.as_ref()
    }

    /// Records a step error as the failure (if none was seen before).
    pub fn observe_error(&mut self, time: f64, e: &StepError) -> &Failure {
        self.failure
            .get_or_insert_with(|| classify_step_error(e, time))
    }
}

#[cfg(test)]
mod tests;
