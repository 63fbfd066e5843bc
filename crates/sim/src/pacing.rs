//! Real-time pacing for a robot in the loop: simulated time advances in step with a wall
//! clock, never ahead of it, and the pacer says when the simulation falls behind.
//!
//! After each step the caller hands the pacer the simulated time t. The pacer holds the
//! wall-clock time w₀ and simulated time t₀ it started at; the state at t is due at wall
//! time w₀ + (t − t₀). If the clock is earlier than that, the pacer sleeps until it is
//! not (a step is never delivered before its time: the simulation never runs ahead of
//! the wall clock). If the clock is later, the run is late by the lag
//! now − (w₀ + t − t₀); a lag above the tolerance counts as *behind*. A late run does not
//! sleep, so it catches up if later steps are cheaper than their dt.
//!
//! The clock is a trait, so tests drive the pacer with a fake clock whose time moves
//! only when the test (or a sleep) moves it; [`WallClock`] is the real one.
//!
//! ```
//! use deform_sim::pacing::{Clock, Pacer};
//!
//! /// A clock that moves by what it sleeps and by what a step costs.
//! struct Fake(f64);
//! impl Clock for Fake {
//!     fn now(&mut self) -> f64 { self.0 }
//!     fn sleep(&mut self, s: f64) { self.0 += s; }
//! }
//! let mut pacer = Pacer::new(Fake(0.0), 0.0, 1e-3);
//! pacer.clock_mut().0 += 0.004; // a step of dt = 0.01 s took 4 ms
//! pacer.pace(0.01);
//! assert_eq!(pacer.clock_mut().now(), 0.01); // waited until the state was due
//! ```

use std::time::{Duration, Instant};

/// A source of wall-clock time (s, from any origin) that can wait.
pub trait Clock {
    /// The time now, s.
    fn now(&mut self) -> f64;
    /// Waits at least `seconds` (> 0).
    fn sleep(&mut self, seconds: f64);
}

/// The real clock: seconds since it was made, `std::thread::sleep` to wait.
#[derive(Clone, Copy, Debug)]
pub struct WallClock {
    origin: Instant,
}

impl Default for WallClock {
    fn default() -> Self {
        Self {
            origin: Instant::now(),
        }
    }
}

impl Clock for WallClock {
    fn now(&mut self) -> f64 {
        self.origin.elapsed().as_secs_f64()
    }
    fn sleep(&mut self, seconds: f64) {
        std::thread::sleep(Duration::from_secs_f64(seconds));
    }
}

/// What one [`Pacer::pace`] call found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pace {
    /// The state was early (or on time within the tolerance); the pacer waited this
    /// long, s (0 when it was not early).
    OnTime {
        /// Seconds slept.
        waited: f64,
    },
    /// The state was late by more than the tolerance, s.
    Behind {
        /// now − due, s.
        lag: f64,
    },
}

/// What a paced run did, for reports (`summary.json` `pace`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PaceReport {
    /// Steps paced.
    pub steps: u64,
    /// Of those, steps delivered later than the tolerance.
    pub behind_steps: u64,
    /// The largest lag seen, s (0 if never late).
    pub max_lag: f64,
    /// Simulated time of the first late step, s (`None`: never behind).
    pub first_behind_time: Option<f64>,
    /// Total time slept, s.
    pub slept: f64,
}

/// Keeps simulated time in step with a [`Clock`] (module docs).
#[derive(Debug)]
pub struct Pacer<C: Clock> {
    clock: C,
    wall0: f64,
    sim0: f64,
    tolerance: f64,
    report: PaceReport,
}

impl<C: Clock> Pacer<C> {
    /// Starts pacing now, at simulated time `sim_time` (s); a lag above `tolerance`
    /// (s, ≥ 0) counts as behind.
    pub fn new(mut clock: C, sim_time: f64, tolerance: f64) -> Self {
        let wall0 = clock.now();
        Self {
            clock,
            wall0,
            sim0: sim_time,
            tolerance: tolerance.max(0.0),
            report: PaceReport::default(),
        }
    }

    /// The state at simulated time `sim_time` is ready: waits until it is due, or
    /// reports how late it is.
    pub fn pace(&mut self, sim_time: f64) -> Pace {
        self.report.steps += 1;
        let due = self.wall0 + (sim_time - self.sim0);
        let mut waited = 0.0;
        // `sleep` may return early on some platforms: wait until the clock says so.
        loop {
            let now = self.clock.now();
            let early = due - now;
            if early <= 0.0 {
                break;
            }
            self.clock.sleep(early);
            waited += early;
        }
        self.report.slept += waited;
        if waited > 0.0 {
            return Pace::OnTime { waited };
        }
        let lag = self.clock.now() - due;
        if lag > self.tolerance {
            self.report.behind_steps += 1;
            self.report.max_lag = self.report.max_lag.max(lag);
            self.report.first_behind_time.get_or_insert(sim_time);
            Pace::Behind { lag }
        } else {
            Pace::OnTime { waited: 0.0 }
        }
    }

    /// What the pacer has done so far.
    pub fn report(&self) -> PaceReport {
        self.report
    }

    /// The clock (for a test's fake clock, or to read the time).
    pub fn clock_mut(&mut self) -> &mut C {
        &mut self.clock
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fake clock: time moves only by `sleep` and by what a test charges for a step.
    struct Fake {
        t: f64,
        sleeps: u32,
    }

    impl Clock for Fake {
        fn now(&mut self) -> f64 {
            self.t
        }
        fn sleep(&mut self, s: f64) {
            assert!(s > 0.0);
            self.t += s;
            self.sleeps += 1;
        }
    }

    fn pacer(t0: f64) -> Pacer<Fake> {
        Pacer::new(Fake { t: 5.0, sleeps: 0 }, t0, 1e-3)
    }

    /// Steps cheaper than their dt: every state is delivered exactly when due, never
    /// before, and nothing is behind.
    #[test]
    fn a_fast_simulation_never_runs_ahead_of_the_clock() {
        let (dt, cost) = (0.01, 0.003);
        let mut p = pacer(0.2);
        let mut t = 0.2;
        for _ in 0..100 {
            p.clock_mut().t += cost;
            t += dt;
            let pace = p.pace(t);
            let now = p.clock_mut().now();
            // The wall time since the start is at least the simulated time since it.
            assert!(now - 5.0 >= t - 0.2 - 1e-12, "ran ahead: {now} for t = {t}");
            assert!((now - 5.0 - (t - 0.2)).abs() < 1e-9);
            assert!(matches!(pace, Pace::OnTime { waited } if (waited - (dt - cost)).abs() < 1e-9));
        }
        let r = p.report();
        assert_eq!(
            (r.steps, r.behind_steps, r.first_behind_time),
            (100, 0, None)
        );
        assert!((r.slept - 100.0 * (dt - cost)).abs() < 1e-9);
    }

    /// Steps dearer than their dt: the pacer never sleeps, reports every step late by
    /// the growing lag n (cost − dt), and the first late step's time.
    #[test]
    fn a_slow_simulation_is_reported_behind_with_its_lag() {
        let (dt, cost) = (0.01, 0.025);
        let mut p = pacer(0.0);
        for n in 1..=20 {
            p.clock_mut().t += cost;
            let pace = p.pace(n as f64 * dt);
            let lag = n as f64 * (cost - dt);
            assert!(matches!(pace, Pace::Behind { lag: l } if (l - lag).abs() < 1e-9));
        }
        let r = p.report();
        assert_eq!(p.clock_mut().sleeps, 0);
        assert_eq!((r.steps, r.behind_steps), (20, 20));
        assert!((r.max_lag - 20.0 * 0.015).abs() < 1e-9);
        assert_eq!(r.first_behind_time, Some(0.01));
    }

    /// One slow step, then cheap ones: late once, then it catches up without sleeping
    /// and is paced again; a lag within the tolerance is on time.
    #[test]
    fn a_late_run_catches_up_and_a_small_lag_is_on_time() {
        let mut p = pacer(0.0);
        p.clock_mut().t += 0.05; // the first step (dt 0.01) took 50 ms
        assert!(matches!(p.pace(0.01), Pace::Behind { .. }));
        let mut t = 0.01;
        let mut caught_up = None;
        for k in 0..20 {
            p.clock_mut().t += 0.003;
            t += 0.01;
            if let Pace::OnTime { waited } = p.pace(t) {
                if waited > 0.0 && caught_up.is_none() {
                    caught_up = Some(k);
                }
            }
            assert!(p.clock_mut().now() - 5.0 >= t - 1e-12 || caught_up.is_none());
        }
        // Late by 40 ms, gaining 7 ms a step: still 5 ms late after the 5th cheap step,
        // early (so it waits) at the 6th.
        assert_eq!(caught_up, Some(5));
        assert_eq!(p.report().behind_steps, 6);
        let mut q = pacer(0.0);
        q.clock_mut().t += 0.0105;
        assert_eq!(q.pace(0.01), Pace::OnTime { waited: 0.0 });
        assert_eq!(q.report().behind_steps, 0);
    }

    /// The real clock: a paced loop of 20 steps of 5 ms takes at least 100 ms of wall
    /// time (a lower bound only; sleeping longer is allowed).
    #[test]
    fn the_wall_clock_pacer_waits_for_the_simulated_time() {
        let start = Instant::now();
        let mut p = Pacer::new(WallClock::default(), 0.0, 1e-3);
        for n in 1..=20 {
            p.pace(n as f64 * 0.005);
        }
        assert!(start.elapsed().as_secs_f64() >= 0.1);
        assert_eq!(p.report().steps, 20);
    }
}
