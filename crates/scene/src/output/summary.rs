//! `summary.json`: what ran, how long it took, and why it stopped.

use std::path::Path;

use super::{write_atomic, OutputError};

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// Reached `end_time`.
    Completed,
    /// Interrupted (Ctrl-C) after finishing a step.
    Interrupted,
    /// A position, velocity or F became NaN or infinite.
    NonFinite,
    /// det F ≤ 0 for a non-invertible law.
    Inverted,
    /// A particle left the domain.
    LeftDomain,
    /// dt above the stable limit.
    Unstable,
    /// An implicit solve failed.
    NoConvergence,
    /// An output file could not be written.
    OutputError,
    /// A body whose law cannot fracture split into pieces, and the scene says it must
    /// stay whole (`must_stay_whole = true`).
    NumericalFracture,
}

/// What real-time pacing did over a run (`summary.json` `pace`).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PaceSummary {
    /// Steps delivered later than 1 ms after their simulated time.
    pub behind_steps: u64,
    /// The largest lag behind the wall clock, s.
    pub max_lag_s: f64,
    /// Simulated time of the first late step, s (`null`: it kept real time).
    pub first_behind_time: Option<f64>,
    /// Wall time spent waiting for the clock, s.
    pub slept_s: f64,
}

/// The contents of `summary.json`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// SHA-256 of the scene text, hex.
    pub scene_hash: String,
    /// The scene file as given (`<built-in>` for the default scene).
    pub scene: String,
    /// deform's version.
    pub deform_version: String,
    /// Versions of the solver and core crates and the rustc that built them.
    pub versions: std::collections::BTreeMap<String, String>,
    /// "mpm" or "sph".
    pub solver: String,
    /// "f64" or "f32".
    pub precision: String,
    /// Worker threads.
    pub threads: usize,
    /// Number of particles.
    pub particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached, s.
    pub simulated_time: f64,
    /// Wall-clock time of the step loop (steps, diagnostics and output), s.
    pub wall_seconds: f64,
    /// Wall-clock time inside the solver's `step` only, s.
    pub step_seconds: f64,
    /// step_seconds / (steps × particles), ns.
    pub ns_per_particle_step: f64,
    /// simulated_time / wall_seconds: above 1 is faster than real time.
    pub real_time_factor: f64,
    /// Frames written.
    pub frames: usize,
    /// The numerical-fracture watch: the most pieces the bodies whose law cannot fracture
    /// were in together at one frame (their count at t = 0 if they never split; `null`
    /// when no such body is watched).
    pub pieces: Option<usize>,
    /// Time of the first frame at which one of them was in more pieces than at t = 0, s
    /// (`null` if never).
    pub first_split_time: Option<f64>,
    /// Real-time pacing (`deform run --pace`; `null` without it).
    pub pace: Option<PaceSummary>,
    /// Why the run stopped.
    pub stop_reason: StopReason,
    /// The error message when the run did not complete, else empty.
    pub message: String,
}

impl Summary {
    /// Writes pretty-printed JSON atomically.
    pub fn write(&self, path: &Path) -> Result<(), OutputError> {
        let mut text = serde_json::to_string_pretty(self).expect("a summary always serialises");
        text.push('\n');
        write_atomic(path, text.as_bytes())
    }
}
