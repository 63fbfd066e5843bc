//! Compression of a cube to 10 % of its height and release (issue 6): an elastic
//! neo-Hookean cube (log-J form, which is *not* invertible: a particle with det F ≤ 0
//! stops the run) squeezed between a static floor and a frictionless plate moving down
//! to a gap of 10 % of the cube's height, then back up. No gravity, so nothing but
//! elasticity restores the shape. After release the case damps the particle velocities
//! (and APIC's affine matrices) mass-proportionally, v ← e^(−ζ dt) v with ζ = 40 /s, so
//! the cube comes to rest instead of ringing forever: the time mean of a large
//! nonlinear oscillation is not the rest shape, a rest state is. Pass: no particle
//! inverts (the solver's guard, and min det F > 0 throughout), and the rest shape is
//! the initial one (mean height and width of the particle cloud over the last 0.1 s
//! within 5 % of the initial).
//!
//! The particle push-out (`pushout.rs`) is off here, on purpose, and the case shows why.
//! The push-out moves particles that crept into the moving plate back to its surface
//! without changing their F: under a sustained press it stacks them on the surface, a
//! compaction the deformation gradient never sees. Session 2 measured it with the
//! push-out on: after release det F relaxes to ≈ 1 (mean 1.01) but the particles keep
//! 72 % (dx = 1 cm) / 84 % (5 mm) of the height. The grid condition alone keeps the
//! volume measure consistent (the recovery rows pass) at the price of a contact skin:
//! the material stops about half a cell short of each surface, so a plate gap of 10 %
//! leaves the particle cloud at 15.6 % of its height at dx = 5 mm (19.7 % at 1 cm).
//! The full run therefore also drives the plate to a 6 % gap, which squeezes the
//! cloud itself to ≤ 12 % (11.6 % measured), and reports the push-out variant as
//! information rows.

use std::sync::Arc;
use std::time::Instant;

use deform_core::collider::{Boundary, Collider, Keyframe, Motion, Pose, Shape};
use deform_core::solver::{FrameData, Solver};
use deform_materials::elastic::neo_hookean::NeoHookean;
use deform_mpm::{Body, MaterialGroup, MpmParams, MpmSolver, Volume, Wall};

use super::{CaseResult, Plot, Report};

/// Cube side, m; the cube sits on the floor plane y = 0.1 m.
const SIDE: f64 = 0.1;
const FLOOR: f64 = 0.1;
const CASE: &str = "compression-10%";
/// Mass-proportional damping rate after release, 1/s: the vibration amplitude decays
/// as e^(−ζ t / 2), to 0.25 % of its value by the end.
const DAMPING: f64 = 40.0;

fn extents(frame: &FrameData) -> (f64, f64) {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &frame.position {
        for d in 0..3 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    (hi[1] - lo[1], hi[0] - lo[0])
}

/// The plate: its bottom goes from the cube's top down to a gap of `gap` × SIDE above
/// the floor in `t_press`, then up and away by 2 `t_press`.
fn plate(t_press: f64, gap: f64) -> Collider {
    let half = 0.05;
    let at = |time: f64, bottom: f64| Keyframe {
        time,
        position: [0.2, bottom + half, 0.2],
        orientation: [1.0, 0.0, 0.0, 0.0],
    };
    Collider {
        name: "plate".into(),
        shape: Shape::Box {
            half_extents: [0.19, half, 0.19],
        },
        motion: Motion::Keyframed {
            keyframes: vec![
                at(0.0, FLOOR + SIDE),
                at(t_press, FLOOR + gap * SIDE),
                at(2.0 * t_press, FLOOR + 2.0 * SIDE),
            ],
        },
        boundary: Boundary::Separate,
        friction: 0.0,
        reference_point: [0.0; 3],
    }
}

/// What one run measured.
struct Outcome {
    particles: usize,
    /// Smallest det F seen (−∞ if the run stopped).
    jmin: f64,
    /// Smallest particle-cloud height / initial.
    hmin: f64,
    /// abs(mean height / initial − 1) and abs(mean width / initial − 1), last 0.1 s.
    height_err: f64,
    width_err: f64,
    trace: Vec<(f64, f64)>,
    wall_s: f64,
    /// Why the run stopped early, if it did.
    failed: Option<String>,
}

fn run_one(dx: f64, gap: f64, pushout: bool) -> Result<Outcome, String> {
    let mut params = MpmParams::new([0.0; 3], [0.4; 3], dx);
    params.gravity = [0.0; 3];
    params.wall = Wall::None;
    params.particle_pushout = pushout;
    let (e, nu, rho) = (1e5, 0.3, 1000.0);
    let (mu, lambda) = deform_core::material::lame(e, nu);
    let materials = vec![MaterialGroup {
        name: "neo-hookean".into(),
        law: Arc::new(NeoHookean::<f64>::new(mu, lambda)),
        density: rho,
    }];
    let h = dx / 2.0;
    let m = (SIDE / h).round() as usize;
    let mut positions = Vec::with_capacity(m * m * m);
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                positions.push([
                    0.15 + (i as f64 + 0.5) * h,
                    FLOOR + (j as f64 + 0.5) * h,
                    0.15 + (k as f64 + 0.5) * h,
                ]);
            }
        }
    }
    let body = Body::new(0, positions, Volume::Uniform(h * h * h));
    let floor = Collider {
        name: "floor".into(),
        shape: Shape::HalfSpace {
            normal: [0.0, 1.0, 0.0],
        },
        motion: Motion::Static {
            pose: Pose::at([0.0, FLOOR, 0.0]),
        },
        boundary: Boundary::Separate,
        friction: 0.0,
        reference_point: [0.0; 3],
    };
    // Plate: down in 0.15 s (0.6 m/s, slow against the 11.6 m/s P wave), back up and
    // away by 0.3 s; the cube then comes to rest under damping until 0.6 s.
    let (t_press, t_end) = (0.15, 0.6);
    let mut s = MpmSolver::<f64>::new(
        params,
        materials,
        vec![body],
        vec![floor, plate(t_press, gap)],
        vec![],
    )
    .map_err(|e| e.to_string())?;
    let mut frame = FrameData::default();
    s.frame(&mut frame);
    let (h0, w0) = extents(&frame);
    let t0 = Instant::now();
    let (mut jmin, mut hmin) = (f64::INFINITY, f64::INFINITY);
    let (mut hsum, mut wsum, mut nlate) = (0.0, 0.0, 0usize);
    let mut trace = Vec::new();
    let mut failed = None;
    while s.time() < t_end {
        let dt = s.stable_dt().min(t_end - s.time()).max(1e-9);
        if let Err(e) = s.step(dt) {
            failed = Some(format!("t = {:.4} s: {e}", s.time()));
            break;
        }
        if s.time() > 2.0 * t_press {
            // Mass-proportional damping after release: v, C ← e^(−ζ dt) (v, C).
            let k = (-DAMPING * dt).exp();
            let parts = s.particles_mut();
            parts.velocities_mut().iter_mut().for_each(|v| *v *= k);
            parts.affine_mut().iter_mut().for_each(|c| *c *= k);
        }
        jmin = jmin.min(s.diagnostics().min_jacobian);
        s.frame(&mut frame);
        let (hh, ww) = extents(&frame);
        hmin = hmin.min(hh / h0);
        if s.time() > t_end - 0.1 {
            hsum += hh;
            wsum += ww;
            nlate += 1;
        }
        trace.push((s.time(), hh / h0));
    }
    let (height_err, width_err) = if nlate > 0 && failed.is_none() {
        (
            (hsum / nlate as f64 / h0 - 1.0).abs(),
            (wsum / nlate as f64 / w0 - 1.0).abs(),
        )
    } else {
        (f64::INFINITY, f64::INFINITY)
    };
    Ok(Outcome {
        particles: s.particle_count(),
        jmin: if failed.is_some() {
            f64::NEG_INFINITY
        } else {
            jmin
        },
        hmin,
        height_err,
        width_err,
        trace,
        wall_s: t0.elapsed().as_secs_f64(),
        failed,
    })
}

/// Runs the case. Quick: dx = 1 cm (8,000 particles), plate gap 10 %. Full: dx = 5 mm
/// (64,000 particles), gaps 10 % and 6 %, plus the push-out variant at 1 cm.
pub fn run(quick: bool, r: &mut Report) {
    let mut runs = vec![(0.01, 0.1, false)];
    if !quick {
        runs = vec![(0.005, 0.1, false), (0.005, 0.06, false), (0.01, 0.1, true)];
    }
    let mut curves = Vec::new();
    for (dx, gap, pushout) in runs {
        let v = format!(
            "quadratic APIC f64, neo-hookean, plate gap {:.0} %, push-out {}",
            100.0 * gap,
            if pushout { "on" } else { "off" }
        );
        let o = match run_one(dx, gap, pushout) {
            Ok(o) => o,
            Err(e) => {
                r.notes.push(format!("{CASE} ({v}): {e}"));
                continue;
            }
        };
        if let Some(e) = &o.failed {
            r.notes.push(format!("{CASE} ({v}): {e}"));
        }
        let res = format!("dx = {dx} m, {} particles", o.particles);
        let row = |measure: &str, error: f64, tol: f64| {
            let row =
                CaseResult::below(CASE, "mpm", &v, res.clone(), measure, error, tol, o.wall_s);
            if pushout {
                // The push-out variant documents the trade-off: information only.
                row.judged("—", error.is_finite())
            } else {
                row
            }
        };
        r.results.push(
            CaseResult::info(CASE, "mpm", &v, res.clone(), "min det F", o.jmin, o.wall_s)
                .judged("> 0", o.jmin > 0.0),
        );
        let hmin = CaseResult::info(
            CASE,
            "mpm",
            &v,
            res.clone(),
            "min particle-cloud height / initial",
            o.hmin,
            o.wall_s,
        );
        r.results.push(if gap < 0.1 {
            hmin.judged("≤ 0.12", o.hmin <= 0.12)
        } else {
            hmin
        });
        r.results.push(row(
            "abs(mean height / initial − 1), last 0.1 s",
            o.height_err,
            0.05,
        ));
        r.results.push(row(
            "abs(mean width / initial − 1), last 0.1 s",
            o.width_err,
            0.05,
        ));
        curves.push((
            v.replace("quadratic APIC f64, neo-hookean, ", ""),
            o.trace,
            true,
        ));
    }
    if !quick {
        r.plots.push(Plot {
            file: "compression_height.svg".into(),
            title: "cube squeezed and released: particle-cloud height / initial".into(),
            x_label: "t (s)".into(),
            y_label: "height / initial".into(),
            log: false,
            curves,
        });
    }
}

#[cfg(test)]
mod tests {
    fn check(quick: bool) {
        let mut r = super::Report::default();
        super::run(quick, &mut r);
        for row in &r.results {
            println!(
                "{} {} {} = {:.4e} ({})",
                row.case, row.resolution, row.measure, row.error, row.tolerance
            );
        }
        assert!(r.notes.is_empty(), "{:?}", r.notes);
        assert!(r.results.iter().all(|x| x.pass), "{:?}", r.results);
    }

    /// The quick variant (dx = 1 cm), as CI runs it.
    #[test]
    fn quick_compression_recovers() {
        check(true);
    }

    /// The full variant (dx = 5 mm, two gaps, and the push-out variant), ~5 min.
    #[test]
    #[ignore = "~5 min: the full deform validate variant (dx = 5 mm)"]
    fn full_compression_recovers() {
        check(false);
    }
}
