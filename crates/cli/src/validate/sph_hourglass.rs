//! Zero-energy-mode (hourglass) control on and off (issue 4): the clamped bar of
//! `docs/reference-cases.md` in bending (1325 particles, 5 across, v_y = 0.05 (x/L)² m/s),
//! explicit at dt = 1e−4 s for 1 s, hourglass weight α = 0 and α = 0.1. Reported: the
//! free-end deflection and the RMS relative pair error |F_i X_ij − x_ij| / |X_ij|
//! (Ganzenmüller 2015), the amplitude of the modes the corrected gradient cannot see.
//! Full run only (about a minute).

use std::time::Instant;

use super::sph_studies::hourglass_study;

use super::{CaseResult, Plot, Report};

/// The case; the plots `sph_hourglass_tip.svg` and `sph_hourglass_measure.svg`.
pub fn run(quick: bool, r: &mut Report) {
    if quick {
        return;
    }
    let case = "sph-hourglass-on-off";
    let mut tip = Vec::new();
    let mut measure = Vec::new();
    for alpha in [0.0, 0.1] {
        let t0 = Instant::now();
        match hourglass_study(alpha, 1e-4, 1.0) {
            Ok((samples, failure)) => {
                let wall = t0.elapsed().as_secs_f64();
                let last = samples[samples.len() - 1];
                let max = samples.iter().map(|s| s.2).fold(0.0, f64::max);
                if let Some(f) = &failure {
                    r.notes.push(format!(
                        "hourglass α = {alpha}: stopped at t = {:.4} s: {f}",
                        last.0
                    ));
                }
                r.results.push(CaseResult::info(
                    case,
                    "sph",
                    &format!("α = {alpha}"),
                    "clamped bar, 1325 particles",
                    "max RMS |ε_ij| / |X_ij| over 1 s",
                    max,
                    wall,
                ));
                r.notes.push(format!(
                    "hourglass α = {alpha}: pair error max {max:.3e}, at the end {:.3e}; free-end deflection at t = {:.3} s: {:.5} m{}",
                    last.2,
                    last.0,
                    last.1,
                    if failure.is_some() { " (run failed)" } else { "" }
                ));
                let stride = (samples.len() / 500).max(1);
                tip.push((
                    format!("α = {alpha}"),
                    samples.iter().step_by(stride).map(|s| (s.0, s.1)).collect(),
                    true,
                ));
                measure.push((
                    format!("α = {alpha}"),
                    samples.iter().step_by(stride).map(|s| (s.0, s.2)).collect(),
                    true,
                ));
            }
            Err(e) => r.notes.push(format!("hourglass α = {alpha}: {e}")),
        }
    }
    r.plots.push(Plot {
        file: "sph_hourglass_tip.svg".into(),
        title: "clamped bar in bending: free-end deflection, hourglass control on/off".into(),
        x_label: "t (s)".into(),
        y_label: "u_y (m)".into(),
        log: false,
        curves: tip,
    });
    r.plots.push(Plot {
        file: "sph_hourglass_measure.svg".into(),
        title: "clamped bar in bending: RMS pair error |F X_ij − x_ij| / |X_ij|".into(),
        x_label: "t (s)".into(),
        y_label: "RMS relative pair error".into(),
        log: false,
        curves: measure,
    });
}

#[cfg(test)]
mod tests {
    /// Writes the figures of `docs/sph.md` (run by hand, about a minute).
    #[test]
    #[ignore = "writes docs/img/sph_hourglass_*.svg"]
    fn write_hourglass_figures() {
        let mut r = super::Report::default();
        super::run(false, &mut r);
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/img");
        for p in &r.plots {
            super::super::plot::write_svg(p, &dir.join(&p.file)).unwrap();
        }
        for n in &r.notes {
            eprintln!("{n}");
        }
    }
}
