//! A run loop with periodic checkpoints, optional pacing to the wall clock and a
//! real-time report: the library form of `deform run --checkpoint-every SECONDS`,
//! `--resume FILE`, `--pace` and `realtime = true`.

use std::path::{Path, PathBuf};

use crate::pacing::{PaceReport, Pacer, WallClock};
use crate::{SimError, Simulation};

/// Options of [`run`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunOptions {
    /// Stop when the simulated time reaches this, s.
    pub end_time: f64,
    /// Write a checkpoint every this many simulated seconds (`None`: never).
    pub checkpoint_every: Option<f64>,
    /// Directory for the checkpoints, named `checkpoint_<step>.bin`.
    pub checkpoint_dir: PathBuf,
    /// Restore this checkpoint before stepping.
    pub resume: Option<PathBuf>,
    /// Keep simulated time in step with the wall clock ([`crate::pacing`]): each step
    /// is delivered to `on_step` no earlier than its simulated time after the start.
    pub pace: bool,
}

/// What [`run`] did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunReport {
    /// Steps taken in this call.
    pub steps: u64,
    /// Simulated time at the end, s.
    pub time: f64,
    /// Checkpoints written, in order.
    pub checkpoints: Vec<PathBuf>,
    /// Simulated seconds per wall-clock second over this call.
    pub realtime_factor: f64,
    /// Smallest and largest dt used, s.
    pub dt_range: (f64, f64),
    /// What the pacing did (`RunOptions::pace`; `None` without it).
    pub pace: Option<PaceReport>,
}

/// Path of the checkpoint written after `step` steps.
pub fn checkpoint_path(dir: &Path, step: u64) -> PathBuf {
    dir.join(format!("checkpoint_{step:09}.bin"))
}

/// Steps `sim` to `opts.end_time`, writing checkpoints on the way; `on_step` sees the
/// simulation after every step (outputs, control).
pub fn run(
    sim: &mut Simulation,
    opts: &RunOptions,
    mut on_step: impl FnMut(&mut Simulation) -> Result<(), SimError>,
) -> Result<RunReport, SimError> {
    if let Some(p) = &opts.resume {
        sim.restore(p)?;
    }
    if let Some(every) = opts.checkpoint_every {
        if !(every.is_finite() && every > 0.0) {
            return Err(SimError::BadCommand(format!(
                "checkpoint interval must be > 0 s, got {every}"
            )));
        }
        std::fs::create_dir_all(&opts.checkpoint_dir).map_err(|error| SimError::Io {
            path: opts.checkpoint_dir.display().to_string(),
            error,
        })?;
    }
    sim.reset_realtime_factor();
    let mut report = RunReport {
        dt_range: (f64::INFINITY, 0.0),
        ..Default::default()
    };
    let mut next_ck = opts
        .checkpoint_every
        .map(|e| ((sim.time() / e).floor() + 1.0) * e);
    // Late by more than a millisecond counts as behind.
    let mut pacer = opts
        .pace
        .then(|| Pacer::new(WallClock::default(), sim.time(), 1e-3));
    while sim.time() < opts.end_time {
        let dt = sim.next_dt().min(opts.end_time - sim.time()).max(1e-300);
        let info = sim.step_dt(dt)?;
        report.steps += 1;
        report.dt_range.0 = report.dt_range.0.min(info.dt);
        report.dt_range.1 = report.dt_range.1.max(info.dt);
        if let Some(p) = &mut pacer {
            p.pace(sim.time());
        }
        on_step(sim)?;
        if let (Some(t), Some(every)) = (next_ck, opts.checkpoint_every) {
            if sim.time() >= t {
                let p = checkpoint_path(&opts.checkpoint_dir, sim.steps());
                sim.save_checkpoint(&p)?;
                report.checkpoints.push(p);
                next_ck = Some(((sim.time() / every).floor() + 1.0) * every);
            }
        }
    }
    report.time = sim.time();
    report.realtime_factor = sim.realtime_factor().unwrap_or(0.0);
    report.pace = pacer.map(|p| p.report());
    Ok(report)
}
