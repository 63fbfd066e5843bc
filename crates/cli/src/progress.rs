//! Progress reporting of a run: an indicatif bar on a terminal, plain lines when
//! stderr is not a terminal, nothing with `--quiet`.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Where progress goes.
pub enum Progress {
    /// A bar with simulated time, steps per second and ETA.
    Bar(indicatif::ProgressBar),
    /// A line every few seconds of wall time.
    Lines {
        /// When the last line was printed.
        last: Instant,
    },
    /// Nothing.
    Quiet,
}

/// Steps per second and an ETA from the simulated-time rate.
fn rates(start: Instant, steps: u64, time: f64, end_time: f64) -> (f64, f64) {
    let wall = start.elapsed().as_secs_f64().max(1e-9);
    let sps = steps as f64 / wall;
    let eta = if time > 0.0 {
        wall * (end_time - time).max(0.0) / time
    } else {
        f64::INFINITY
    };
    (sps, eta)
}

fn eta_text(eta: f64) -> String {
    if !eta.is_finite() {
        "?".into()
    } else if eta < 120.0 {
        format!("{eta:.0} s")
    } else {
        format!("{:.0} min", eta / 60.0)
    }
}

impl Progress {
    /// Bar on a terminal, lines otherwise, or quiet.
    pub fn new(quiet: bool) -> Self {
        if quiet {
            Progress::Quiet
        } else if std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(1000);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{bar:32.cyan/blue} {percent:>3}% {msg}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar.enable_steady_tick(Duration::from_millis(250));
            Progress::Bar(bar)
        } else {
            Progress::Lines {
                last: Instant::now(),
            }
        }
    }

    /// Reports the state after a step.
    pub fn update(&mut self, start: Instant, steps: u64, time: f64, end_time: f64) {
        match self {
            Progress::Quiet => {}
            Progress::Bar(bar) => {
                let (sps, eta) = rates(start, steps, time, end_time);
                bar.set_position((1000.0 * time / end_time).clamp(0.0, 1000.0) as u64);
                bar.set_message(format!(
                    "t = {time:.4} / {end_time} s, step {steps}, {sps:.0} steps/s, ETA {}",
                    eta_text(eta)
                ));
            }
            Progress::Lines { last } => {
                if last.elapsed() >= Duration::from_secs(5) {
                    *last = Instant::now();
                    let (sps, eta) = rates(start, steps, time, end_time);
                    eprintln!(
                        "t = {time:.4} / {end_time} s ({:.0}%), step {steps}, {sps:.0} steps/s, ETA {}",
                        100.0 * time / end_time,
                        eta_text(eta)
                    );
                }
            }
        }
    }

    /// A message that interrupts the bar cleanly.
    pub fn println(&self, msg: &str) {
        match self {
            Progress::Quiet => {}
            Progress::Bar(bar) => bar.println(msg),
            Progress::Lines { .. } => eprintln!("{msg}"),
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Progress::Bar(bar) = self {
            bar.finish_and_clear();
        }
    }
}
