//! The step loop: time-step choice, guards, series rows, frames, summary.
//!
//! ```text
//! write frame 0
//! while t < end_time and not interrupted:
//!     dt = fixed dt, or min(solver.stable_dt(), end_time − t)   (stable_dt includes cfl)
//!     solver.step(dt)?            — on StepError: stop, keep the frames written,
//!                                   write the state only if the solver refused the
//!                                   step (time unchanged: the last good state)
//!     every series_every steps: diagnostics, collider wrenches, probes → series.csv
//!     each frame_every of simulated time: frame_NNNNN.vtu, frames.pvd, and the
//!         numerical-fracture watch (pieces of the bodies whose law cannot fracture;
//!         a split is reported, and stops the run when the scene says must_stay_whole)
//! write the final frame (if not just written) and summary.json
//! ```

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::stability::{FractureWatch, Split};
use deform_core::solver::{FrameData, ProbeReading, Solver, StepError, Wrench};
use deform_scene::checkpoint::{self, HeaderError};
use deform_scene::output::{PaceSummary, RunOutput, SeriesRow, StopReason, Summary};
use deform_scene::{Scene, TimeStep};
use deform_sim::pacing::{Pace, Pacer, WallClock};

use crate::progress::Progress;

/// How the loop ended.
pub struct Outcome {
    /// The summary that was written.
    pub summary: Summary,
    /// The step error, if one stopped the run.
    pub error: Option<StepError>,
    /// The number of the step that failed (counted from t = 0).
    pub failed_step: u64,
    /// Time (s) of the last frame written.
    pub last_frame_time: f64,
}

fn reason(e: &StepError) -> StopReason {
    match e {
        StepError::NonFinite { .. } | StepError::MaterialFailed { .. } => StopReason::NonFinite,
        StepError::Inverted { .. } => StopReason::Inverted,
        StepError::LeftDomain { .. } => StopReason::LeftDomain,
        StepError::Unstable { .. } => StopReason::Unstable,
        StepError::NoConvergence(_) => StopReason::NoConvergence,
    }
}

fn finite(frame: &FrameData) -> bool {
    frame
        .position
        .iter()
        .chain(&frame.velocity)
        .flatten()
        .all(|x| x.is_finite())
}

/// Static facts for the summary.
pub struct RunInfo {
    /// Scene as given.
    pub scene_name: String,
    /// Worker threads.
    pub threads: usize,
    /// `--checkpoint-every`: simulated seconds between checkpoints.
    pub checkpoint_every: Option<f64>,
    /// Where checkpoints go (the output directory).
    pub checkpoint_dir: std::path::PathBuf,
    /// The numerical-fracture watch: the materials whose law cannot fracture (index in
    /// the scene's list, label for messages) and the link radius, m (`None`: no watch).
    pub fracture_watch: Option<(Vec<(u32, String)>, f64)>,
    /// `--pace`: keep simulated time in step with the wall clock (`deform_sim::pacing`).
    pub pace: bool,
}

/// What the numerical-fracture watch of a scene looks at: every material without
/// plasticity whose history, if it has one, cannot part it (`HistoryLaw::may_part`: the
/// viscoelastic law without plasticity cannot; no law of deform has a damage model, so
/// such a body can only split numerically; a plastic body, or one of a UMAT with state
/// variables, may neck and part), labelled with its bodies, and the
/// link radius: one grid cell (MPM `dx`). `None` for SPH: its bodies keep their rest
/// neighbours whatever the distance, so they cannot split (`docs/sph.md`).
pub fn fracture_watch(
    scene: &Scene,
    laws: &[std::sync::Arc<dyn deform_core::Material<f64>>],
) -> Option<(Vec<(u32, String)>, f64)> {
    let dx = scene.mpm.as_ref()?.dx;
    let watched: Vec<(u32, String)> = scene
        .materials
        .iter()
        .zip(laws)
        .enumerate()
        .filter(|(_, (_, law))| {
            !law.has_plasticity() && law.history().is_none_or(|h| !h.may_part())
        })
        .filter_map(|(i, (m, _))| {
            let bodies: Vec<String> = scene
                .bodies
                .iter()
                .enumerate()
                .filter(|(_, b)| b.material == i)
                .map(|(k, _)| (k + 1).to_string())
                .collect();
            (!bodies.is_empty()).then(|| {
                (
                    i as u32,
                    format!("material `{}` (body {})", m.name, bodies.join(", ")),
                )
            })
        })
        .collect();
    (!watched.is_empty()).then_some((watched, dx))
}

fn split_message(s: &Split, radius: f64) -> String {
    format!(
        "numerical fracture: {s}: particles more than a cell ({radius} m) apart, and its law cannot fracture (docs/mpm.md, \"Numerical fracture\")"
    )
}

/// Writes `solver`'s checkpoint to `path` (atomically: `deform_scene::output::write_atomic`):
/// the header of `deform_scene::checkpoint` (the scene's physics hash), then the
/// solver's state; the format of `deform_sim::Simulation::save_checkpoint`.
pub fn write_checkpoint(
    solver: &dyn Solver,
    scene: &Scene,
    path: &std::path::Path,
) -> Result<(), String> {
    let mut out = Vec::new();
    checkpoint::write_header(&mut out, &scene.physics_hash);
    if !solver.save_state(&mut out) {
        return Err("this solver cannot write checkpoints".into());
    }
    deform_scene::output::write_atomic(path, &out).map_err(|e| e.to_string())
}

/// The checkpoint file of step `step` at time `t` (s): `checkpoint_<step>_<t>s.bin`,
/// the step zero-padded to 9 digits (names sort by step and never repeat within a run,
/// however small the interval), t with 6 decimals.
pub fn checkpoint_name(step: u64, t: f64) -> String {
    format!("checkpoint_{step:09}_{t:.6}s.bin")
}

/// Restores a checkpoint written by [`write_checkpoint`] (or deform-sim) for `scene`.
pub fn restore_checkpoint(
    solver: &mut dyn Solver,
    scene: &Scene,
    bytes: &[u8],
) -> Result<(), String> {
    let c = checkpoint::read_header(bytes).map_err(|e| match e {
        HeaderError::NotACheckpoint => "not a deform checkpoint".to_string(),
        HeaderError::Version(v) => format!(
            "checkpoint format {v}, this build reads {}",
            checkpoint::VERSION
        ),
        HeaderError::Truncated => "truncated checkpoint header".to_string(),
    })?;
    if c.scene_hash != scene.physics_hash.as_bytes() {
        return Err(format!(
            "checkpoint was written for scene {}, not this one ({}): a material, body, collider, probe or solver setting differs (comments, end_time, threads and [output] may change)",
            String::from_utf8_lossy(c.scene_hash),
            scene.physics_hash
        ));
    }
    solver.restore_state(c.state)
}

/// The number of steps `solver` has taken (those before a restored checkpoint too):
/// series rows of this run are numbered from it.
pub fn first_step(solver: &dyn Solver, scene: &Scene) -> u64 {
    let sim = &scene.simulation;
    solver.step_count().unwrap_or(match sim.dt {
        TimeStep::Fixed(dt) if !sim.realtime => (solver.time() / dt).round() as u64,
        _ => 0,
    })
}

/// Fills `row` from the solver's state: the time, the diagnostics, and the extra columns
/// in the order of `Scene::extra_series_columns` (each collider's force, each probe's
/// reading, then with `torques` (MPM) each collider's torque). `step` and `dt` are the
/// caller's. `deform run` and `deform fit --scene` read their series through it.
pub fn fill_row(
    solver: &dyn Solver,
    torques: bool,
    wrenches: &mut Vec<Wrench>,
    probes: &mut Vec<ProbeReading>,
    row: &mut SeriesRow,
) {
    let d = solver.diagnostics();
    solver.collider_wrenches(wrenches);
    solver.probe_readings(probes);
    row.time = solver.time();
    row.kinetic_energy = d.kinetic_energy;
    row.elastic_energy = d.elastic_energy;
    row.momentum = d.momentum;
    row.com = d.center_of_mass;
    row.extra.clear();
    for w in wrenches.iter() {
        row.extra.extend_from_slice(&w.force);
    }
    for p in probes.iter() {
        row.extra.extend_from_slice(&p.position);
        row.extra.extend_from_slice(&p.velocity);
        row.extra.extend_from_slice(&p.force);
    }
    if torques {
        for w in wrenches.iter() {
            row.extra.extend_from_slice(&w.torque);
        }
    }
}

/// Runs `solver` to the scene's end time, writing into `out`. An output continued
/// from an earlier run (`RunOutput::resume`, frames already indexed) gets no frame
/// at the start time: its next frame is the one the uninterrupted run wrote next.
pub fn run(
    solver: &mut dyn Solver,
    scene: &Scene,
    out: &mut RunOutput,
    info: &RunInfo,
    progress: &mut Progress,
    interrupted: &AtomicBool,
) -> Result<Outcome, deform_scene::output::OutputError> {
    let sim = &scene.simulation;
    let end_time = sim.end_time;
    let frame_every = scene.output.frame_every;
    let series_every = scene.output.series_every as u64;
    let particles = solver.particle_count();
    // `Scene::extra_series_columns` has torque columns for MPM scenes.
    let torques = sim.solver == deform_scene::SolverKind::Mpm;

    let mut frame = FrameData::default();
    let mut wrenches: Vec<Wrench> = Vec::new();
    let mut probes: Vec<ProbeReading> = Vec::new();
    let mut row = SeriesRow::default();

    let start = Instant::now();
    let mut step_seconds = 0.0;
    // Steps of this run; rows are numbered from the solver's own count so a resumed
    // run writes the same rows as one that never stopped.
    let mut steps: u64 = 0;
    let step0 = first_step(solver, scene);
    // Fixed dt: exactly n = round(end_time / dt) steps of dt (no shortened last step,
    // so the discrete answers of `docs/reference-cases.md` hold).
    // (A resumed run counts the steps already taken; real-time mode picks dt itself.)
    let fixed_steps = match sim.dt {
        TimeStep::Fixed(_) if sim.realtime => None,
        TimeStep::Fixed(dt) => Some(
            (((end_time / dt) - 1e-9).ceil().max(1.0) as u64)
                .saturating_sub((solver.time() / dt).round() as u64),
        ),
        TimeStep::Auto => None,
    };
    let mut next_checkpoint = info
        .checkpoint_every
        .map(|e| ((solver.time() / e).floor() + 1.0) * e);

    solver.frame(&mut frame);
    if out.frames() == 0 {
        out.write_frame(solver.time(), &frame)?;
    }
    let mut watch = info
        .fracture_watch
        .as_ref()
        .map(|(m, r)| FractureWatch::new(&frame, m, *r));
    let mut fracture: Option<String> = None;
    // `--pace`: each step waits for its simulated time; late by more than 1 ms is
    // behind, said once on the terminal.
    let mut pacer = info
        .pace
        .then(|| Pacer::new(WallClock::default(), solver.time(), 1e-3));
    let mut said_behind = false;
    // The next frame is due at the first multiple of frame_every after the start time
    // (1 from t = 0; a resumed run writes its frames at the times the uninterrupted
    // run wrote them).
    let mut frames_due: u64 = 1;
    while solver.time() >= frames_due as f64 * frame_every * (1.0 - 1e-9) {
        frames_due += 1;
    }
    let mut last_frame_step = 0;
    let mut last_checkpoint_step = None;
    let mut stop = StopReason::Completed;
    let mut error = None;
    // Simulated time of the last good state (before a failed step).
    let mut good_time = solver.time();

    loop {
        let t = solver.time();
        let done = match fixed_steps {
            Some(n) => steps >= n,
            None => t >= end_time * (1.0 - 1e-12),
        };
        if done {
            break;
        }
        if interrupted.load(Ordering::SeqCst) {
            stop = StopReason::Interrupted;
            break;
        }
        let dt = match sim.dt {
            TimeStep::Fixed(_) if sim.realtime => solver.stable_dt().min(end_time - t),
            TimeStep::Fixed(dt) => dt,
            // The solver's stable dt already includes the scene's CFL number.
            TimeStep::Auto => solver.stable_dt().min(end_time - t),
        };
        let ts = Instant::now();
        let result = solver.step(dt);
        step_seconds += ts.elapsed().as_secs_f64();
        if let Err(e) = result {
            stop = reason(&e);
            progress.println(&format!(
                "step {} at t = {t:.6} s failed: {e}",
                step0 + steps + 1
            ));
            error = Some(e);
            break;
        }
        good_time = solver.time();
        steps += 1;
        let t = solver.time();
        if let Some(p) = &mut pacer {
            if let Pace::Behind { lag } = p.pace(t) {
                if !said_behind {
                    said_behind = true;
                    progress.println(&format!(
                        "behind real time: the state at t = {t:.6} s came {lag:.4} s after its time (--pace); summary.json `pace` has the largest lag"
                    ));
                }
            }
        }
        if let (Some(due), Some(every)) = (next_checkpoint, info.checkpoint_every) {
            if t >= due * (1.0 - 1e-12) {
                let path = info.checkpoint_dir.join(checkpoint_name(step0 + steps, t));
                if let Err(e) = write_checkpoint(&*solver, scene, &path) {
                    progress.println(&format!("checkpoint not written: {e}"));
                }
                last_checkpoint_step = Some(steps);
                // The next multiple of `every` after the one just written, by its index:
                // t may lie a hair below `due` (accepted by the tolerance above), where
                // floor(t / every) + 1 would give `due` again and checkpoint the next
                // step too.
                let mut k = (due / every).round() + 1.0;
                while t >= k * every * (1.0 - 1e-12) {
                    k += 1.0;
                }
                next_checkpoint = Some(k * every);
            }
        }

        if steps % series_every == 0 {
            fill_row(&*solver, torques, &mut wrenches, &mut probes, &mut row);
            row.step = step0 + steps;
            row.dt = dt;
            out.push_row(&row);
        }

        if t >= frames_due as f64 * frame_every * (1.0 - 1e-9) {
            while t >= frames_due as f64 * frame_every * (1.0 - 1e-9) {
                frames_due += 1;
            }
            solver.frame(&mut frame);
            out.write_frame(t, &frame)?;
            last_frame_step = steps;
            if let Some(w) = watch.as_mut() {
                for s in w.observe(t, &frame) {
                    let msg = split_message(&s, w.radius());
                    progress.println(&msg);
                    fracture.get_or_insert(msg);
                }
                if sim.must_stay_whole && fracture.is_some() {
                    stop = StopReason::NumericalFracture;
                    break;
                }
            }
        }
        progress.update(start, steps, t, end_time);
    }

    // The final state: after the end time or an interruption, always; after a failed
    // step, only if the solver refused the step and kept the pre-step state (its time
    // did not move and it is finite: the last good state). A step that failed half
    // way leaves a state that is not written; the frames so far are the good ones.
    let kept = solver.time() == good_time;
    if last_frame_step != steps && (error.is_none() || kept) {
        solver.frame(&mut frame);
        if error.is_none() || finite(&frame) {
            out.write_frame(solver.time(), &frame)?;
            if let (Some(w), None) = (watch.as_mut(), &error) {
                for s in w.observe(solver.time(), &frame) {
                    let msg = split_message(&s, w.radius());
                    progress.println(&msg);
                    fracture.get_or_insert(msg);
                }
                if sim.must_stay_whole && fracture.is_some() && stop == StopReason::Completed {
                    stop = StopReason::NumericalFracture;
                }
            }
        }
    }
    // An interrupted run (Ctrl-C, SIGTERM) that writes checkpoints leaves one of the
    // state it stopped in, to resume from.
    if stop == StopReason::Interrupted
        && info.checkpoint_every.is_some()
        && last_checkpoint_step != Some(steps)
    {
        let path = info
            .checkpoint_dir
            .join(checkpoint_name(step0 + steps, solver.time()));
        if let Err(e) = write_checkpoint(&*solver, scene, &path) {
            progress.println(&format!("checkpoint not written: {e}"));
        }
    }
    progress.finish();

    let wall_seconds = start.elapsed().as_secs_f64();
    let simulated_time = good_time;
    let mut versions = std::collections::BTreeMap::new();
    // Every crate of the workspace shares one version.
    versions.insert("deform".into(), env!("CARGO_PKG_VERSION").into());
    versions.insert("vtk_xml".into(), "1.0".into());
    versions.insert("series_csv".into(), "1".into());
    let summary = Summary {
        scene_hash: scene.hash.clone(),
        scene: info.scene_name.clone(),
        deform_version: env!("CARGO_PKG_VERSION").into(),
        versions,
        solver: match sim.solver {
            deform_scene::SolverKind::Mpm => "mpm".into(),
            deform_scene::SolverKind::Sph => "sph".into(),
        },
        precision: match sim.precision {
            deform_scene::Precision::F64 => "f64".into(),
            deform_scene::Precision::F32 => "f32".into(),
        },
        threads: info.threads,
        particles,
        steps,
        simulated_time,
        wall_seconds,
        step_seconds,
        ns_per_particle_step: if steps > 0 && particles > 0 {
            step_seconds * 1e9 / (steps as f64 * particles as f64)
        } else {
            0.0
        },
        real_time_factor: if wall_seconds > 0.0 {
            simulated_time / wall_seconds
        } else {
            0.0
        },
        frames: out.frames(),
        pieces: watch.as_ref().and_then(FractureWatch::pieces),
        first_split_time: watch.as_ref().and_then(FractureWatch::first_split_time),
        pace: pacer.map(|p| {
            let r = p.report();
            PaceSummary {
                behind_steps: r.behind_steps,
                max_lag_s: r.max_lag,
                first_behind_time: r.first_behind_time,
                slept_s: r.slept,
            }
        }),
        stop_reason: stop,
        message: error.as_ref().map_or(
            match stop {
                StopReason::Interrupted => "interrupted by the user".into(),
                StopReason::NumericalFracture => format!(
                    "{} (the scene sets must_stay_whole = true)",
                    fracture.clone().unwrap_or_default()
                ),
                _ => String::new(),
            },
            |e| {
                format!(
                    "step {} from t = {good_time:.6} s failed: {e}; the last good frame is at t = {:.6} s",
                    step0 + steps + 1,
                    out.last_frame_time().unwrap_or(0.0)
                )
            },
        ),
    };
    out.finish(&summary)?;
    Ok(Outcome {
        summary,
        error,
        failed_step: step0 + steps + 1,
        last_frame_time: out.last_frame_time().unwrap_or(0.0),
    })
}
