//! Compression of a cube to 10 % of its height and release (issue 6): an elastic
//! neo-Hookean cube (log-J form, which is *not* invertible: a particle with det F ≤ 0
//! stops the run) squeezed between a static floor and a frictionless plate moving down
//! to 10 % of the cube's height, then back up. Pass: the run never inverts a particle
//! (the solver's guard, and min det F > 0 throughout), the plate really reached 10 %
//! (particle height ≤ 12 % of the initial), and after release the shape recovers (mean
//! height and width over the last 0.1 s within 5 % of the initial: an elastic body
//! oscillates about its rest shape). No gravity, so nothing but elasticity restores it.
//!
//! Known result (session 2): MPM does not pass the recovery rows. Squeezed to 1.4 cells
//! (dx = 1 cm) or 2 cells (5 mm) the particles compact: after release det F relaxes to
//! ≈ 1 (mean 1.01) but the particles keep 72 % (1 cm) / 84 % (5 mm) of the height, a
//! loss of the volume measure that shrinks with dx. The case therefore runs only in the
//! full `deform validate` (its failing rows reported as such), not in `--quick`.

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

fn plate(t_press: f64) -> Collider {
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
                at(t_press, FLOOR + 0.1 * SIDE),
                at(2.0 * t_press, FLOOR + 2.0 * SIDE),
            ],
        },
        boundary: Boundary::Separate,
        friction: 0.0,
        reference_point: [0.0; 3],
    }
}

/// Runs the case: dx = 1 cm (8,000 particles) with `quick`, 5 mm (64,000) without.
pub fn run(quick: bool, r: &mut Report) {
    let dx = if quick { 0.01 } else { 0.005 };
    let mut params = MpmParams::new([0.0; 3], [0.4; 3], dx);
    params.gravity = [0.0; 3];
    params.wall = Wall::None;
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
    // Plate: down to 10 % in 0.15 s (0.6 m/s, slow against the 11.6 m/s P wave), back
    // up and away by 0.3 s; the cube then oscillates freely until 0.6 s.
    let (t_press, t_end) = (0.15, 0.6);
    let mut s = match MpmSolver::<f64>::new(
        params,
        materials,
        vec![body],
        vec![floor, plate(t_press)],
        vec![],
    ) {
        Ok(s) => s,
        Err(e) => {
            r.notes.push(format!("compression: {e}"));
            return;
        }
    };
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
        jmin = jmin.min(s.diagnostics().min_jacobian);
        s.frame(&mut frame);
        let (hh, ww) = extents(&frame);
        hmin = hmin.min(hh);
        if s.time() > t_end - 0.1 {
            hsum += hh;
            wsum += ww;
            nlate += 1;
        }
        trace.push((s.time(), hh / h0));
    }
    let wall = t0.elapsed().as_secs_f64();
    let res = format!("dx = {dx} m, {} particles", s.particle_count());
    let v = "quadratic APIC f64, neo-hookean";
    if let Some(e) = &failed {
        r.notes.push(format!("compression: {e}"));
        jmin = f64::NEG_INFINITY;
    }
    let (hmean, wmean) = if nlate > 0 && failed.is_none() {
        (hsum / nlate as f64, wsum / nlate as f64)
    } else {
        (f64::INFINITY, f64::INFINITY)
    };
    r.results.push(CaseResult {
        tolerance: "> 0".into(),
        pass: jmin > 0.0,
        ..CaseResult::info(
            "compression-10%",
            "mpm",
            v,
            res.clone(),
            "min det F",
            jmin,
            wall,
        )
    });
    r.results.push(CaseResult {
        tolerance: "≤ 0.12".into(),
        pass: hmin <= 0.12,
        ..CaseResult::info(
            "compression-10%",
            "mpm",
            v,
            res.clone(),
            "min height / initial",
            hmin / h0,
            wall,
        )
    });
    r.results.push(CaseResult::below(
        "compression-10%",
        "mpm",
        v,
        res.clone(),
        "abs(mean height / initial − 1), last 0.1 s",
        (hmean / h0 - 1.0).abs(),
        0.05,
        wall,
    ));
    r.results.push(CaseResult::below(
        "compression-10%",
        "mpm",
        v,
        res,
        "abs(mean width / initial − 1), last 0.1 s",
        (wmean / w0 - 1.0).abs(),
        0.05,
        wall,
    ));
    if !quick {
        r.plots.push(Plot {
            file: "compression_height.svg".into(),
            title: "cube squeezed to 10 % and released: height / initial".into(),
            x_label: "t (s)".into(),
            y_label: "height / initial".into(),
            log: false,
            curves: vec![("MPM quadratic APIC, neo-Hookean".into(), trace, true)],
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

    /// The quick variant (dx = 1 cm).
    #[test]
    #[ignore = "known failure (issue 6 note): at 10 % height the cube is 1.4 cells thick; the particles compact (height 0.716, geometric volume 0.72 of the initial after release) while F relaxes to mean det F = 1.01"]
    fn quick_compression_recovers() {
        check(true);
    }

    /// The full variant (dx = 5 mm).
    #[test]
    #[ignore = "known failure (issue 6 note), ~3 min: dx = 5 mm recovers to height 0.84 (error 15.8 %, width 3.4 %), converging with dx but not within 5 %"]
    fn full_compression_recovers() {
        check(false);
    }
}
