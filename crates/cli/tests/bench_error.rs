//! The error measure of `deform bench --scene` (`deform_cli::front_error`): a pure
//! function of two series tables.

use deform_cli::front_error::{error, pareto, smoothed, Measure, Series};

/// A pinch-like series: two fingers' forces (x only) and the centre of mass, at `times`.
fn series(times: &[f64], grip: impl Fn(f64) -> f64, lift: impl Fn(f64) -> f64) -> Series {
    let columns = [
        "step", "time", "com_x", "com_y", "com_z", "left_fx", "left_fy", "left_fz", "right_fx",
        "right_fy", "right_fz",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let rows = times
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            vec![
                i as f64,
                t,
                0.08,
                0.04 + lift(t),
                0.08,
                grip(t),
                0.1 * t,
                0.0,
                -grip(t),
                0.2 * t,
                0.0,
            ]
        })
        .collect();
    Series { columns, rows }
}

fn grip_measure(window: (f64, f64)) -> Measure {
    Measure::Grip {
        fingers: vec![
            ("left".into(), [1.0, 0.0, 0.0]),
            ("right".into(), [-1.0, 0.0, 0.0]),
        ],
        window,
        up: [0.0, 1.0, 0.0],
    }
}

fn tool_measure(window: (f64, f64)) -> Measure {
    Measure::ToolForce {
        tools: vec!["left".into(), "right".into()],
        window,
    }
}

fn grid(n: usize, dt: f64) -> Vec<f64> {
    (1..=n).map(|i| i as f64 * dt).collect()
}

#[test]
fn a_series_against_itself_is_exactly_zero() {
    let t = grid(500, 2e-4);
    let s = series(&t, |t| 3.0 * (t * 40.0).sin().abs(), |t| 0.1 * t);
    for m in [grip_measure((0.0, 0.0901)), tool_measure((0.0, 0.1))] {
        let e = error(&m, &s, &s).unwrap();
        assert_eq!(e.error, 0.0, "{m:?}");
        assert_eq!(e.rms, 0.0);
        assert!(e.peak > 2.9, "peak {}", e.peak);
    }
    let e = error(&grip_measure((0.0, 0.0901)), &s, &s).unwrap();
    assert_eq!(e.samples, 450, "rows with t ≤ 0.0901 s");
    assert_eq!(e.lift, e.lift_reference);
    assert!((e.lift.unwrap() - 0.1 * (0.1 - 2e-4)).abs() < 1e-15);
}

#[test]
fn a_constant_offset_gives_offset_over_peak() {
    // The run is sampled at other times than the reference: its linear traces are
    // interpolated exactly (to round-off), so only the offset of 0.3 N is left.
    let tr = grid(900, 1e-4);
    // The run's rows start where the reference's do (before its first row the run is
    // clamped) and reach past its end.
    let tu: Vec<f64> = (0..301).map(|i| 1e-4 + i as f64 * 3e-4).collect();
    let reference = series(&tr, |t| 10.0 * t, |_| 0.0);
    let run = series(&tu, |t| 10.0 * t + 0.3, |_| 0.0);
    let e = error(&grip_measure((0.0, 0.1)), &reference, &run).unwrap();
    assert!((e.rms - 0.3).abs() < 1e-12, "rms {}", e.rms);
    assert!((e.peak - 0.9).abs() < 1e-12, "peak {}", e.peak);
    assert!((e.error - 0.3 / 0.9).abs() < 1e-12, "error {}", e.error);
    // Tool force: |ΔF| = 0.3 per tool (the y and z components agree), the peak |F|
    // is the larger finger's at t = 0.09 s.
    let e = error(&tool_measure((0.0, 0.1)), &reference, &run).unwrap();
    let peak = (0.9f64.powi(2) + (0.2 * 0.09f64).powi(2)).sqrt();
    assert!((e.rms - 0.3).abs() < 1e-12, "rms {}", e.rms);
    assert!((e.error - 0.3 / peak).abs() < 1e-12, "error {}", e.error);
}

#[test]
fn the_error_grows_with_the_difference() {
    let t = grid(400, 2.5e-4);
    let reference = series(&t, |t| (t * 50.0).sin(), |t| t);
    let errors: Vec<f64> = [0.01, 0.05, 0.2]
        .iter()
        .map(|&a| {
            let run = series(&t, |t| (t * 50.0).sin() * (1.0 + a), |t| t);
            error(&grip_measure((0.0, 0.1)), &reference, &run)
                .unwrap()
                .error
        })
        .collect();
    assert!(
        errors[0] > 0.0 && errors[0] < errors[1] && errors[1] < errors[2],
        "{errors:?}"
    );
}

#[test]
fn the_lift_height_is_the_rise_of_the_centre_of_mass() {
    let t = grid(100, 1e-3);
    let reference = series(&t, |_| 1.0, |t| if t > 0.05 { 0.01 } else { 0.0 });
    let run = series(&t, |_| 1.0, |t| if t > 0.05 { 0.004 } else { 0.0 });
    let e = error(&grip_measure((0.0, 0.1)), &reference, &run).unwrap();
    assert_eq!(e.error, 0.0);
    assert!((e.lift.unwrap() - 0.004).abs() < 1e-15);
    assert!((e.lift_reference.unwrap() - 0.01).abs() < 1e-15);
}

#[test]
fn a_run_that_ends_early_or_lacks_a_column_is_an_error() {
    let reference = series(&grid(100, 1e-3), |t| t, |_| 0.0);
    let short = series(&grid(50, 1e-3), |t| t, |_| 0.0);
    let e = error(&tool_measure((0.0, 0.1)), &reference, &short).unwrap_err();
    assert!(e.contains("ends at t = 0.050000 s"), "{e}");
    let m = Measure::ToolForce {
        tools: vec!["pin".into()],
        window: (0.0, 0.1),
    };
    let e = error(&m, &reference, &reference).unwrap_err();
    assert!(e.contains("no column `pin_fx`"), "{e}");
}

#[test]
fn series_csv_parses_and_bad_rows_are_located() {
    let s = Series::parse("step,time,a\n1,0.1,2\n2,0.2,\n").unwrap();
    assert_eq!(s.columns, ["step", "time", "a"]);
    assert_eq!(s.rows[0], [1.0, 0.1, 2.0]);
    assert!(s.rows[1][2].is_nan());
    let e = Series::parse("step,time\n1,0.1\n2\n").unwrap_err();
    assert!(e.contains("line 3"), "{e}");
    let e = Series::parse("step,time\n1,x\n").unwrap_err();
    assert!(e.contains("line 2"), "{e}");
}

#[test]
fn pareto_keeps_the_points_nothing_beats() {
    // (real-time factor, error): higher factor and lower error are better.
    let pts = [
        (0.1, 0.01),
        (0.5, 0.05),
        (0.4, 0.06), // beaten by (0.5, 0.05)
        (1.2, 0.2),
        (1.2, 0.3), // beaten by (1.2, 0.2)
        (f64::NAN, 0.0),
        (2.0, 0.5),
    ];
    assert_eq!(pareto(&pts), [true, true, false, true, false, false, true]);
}

/// The moving-average floor: zero for a zero width (the series itself), the constant
/// part of a trace kept, and a ringing of amplitude A about it (averaged out over its
/// period) scored at A / √2 over the peak.
#[test]
fn the_smoothed_reference_keeps_the_mean_and_removes_the_ringing() {
    let t = grid(4000, 1e-4);
    let period = 0.01;
    let ringing = |t: f64| 3.0 + 0.5 * (2.0 * std::f64::consts::PI * t / period).sin();
    let reference = series(&t, ringing, |_| 0.0);
    let m = grip_measure((0.0, 0.4));
    let same = smoothed(&reference, 0.0).unwrap();
    assert_eq!(same, reference);
    assert_eq!(error(&m, &reference, &same).unwrap().error, 0.0);
    let smooth = smoothed(&reference, period).unwrap();
    // Away from the ends the average over one period (101 rows of a 100-row period)
    // is the mean, 3 N, to within 0.5 N / 101.
    let left = smooth.column("left_fx").unwrap();
    for (i, &ti) in t.iter().enumerate() {
        if ti > period && ti < 0.4 - period {
            assert!((left[i] - 3.0).abs() < 6e-3, "t = {ti}: {}", left[i]);
        }
    }
    // Columns that are not forces are untouched.
    assert_eq!(
        smooth.column("com_y").unwrap(),
        reference.column("com_y").unwrap()
    );
    let floor = error(&m, &reference, &smooth).unwrap();
    let want = 0.5 / 2f64.sqrt() / 3.5;
    assert!(
        (floor.error - want).abs() < 0.01 * want,
        "floor {} against {want}",
        floor.error
    );
    // A constant trace has no floor.
    let flat = series(&t, |_| 2.0, |_| 0.0);
    let e = error(&m, &flat, &smoothed(&flat, period).unwrap()).unwrap();
    assert!(e.error < 1e-12, "{}", e.error);
}
