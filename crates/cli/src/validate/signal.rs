//! Periods of sampled oscillations, for the validation cases and the SPH studies: the
//! crossings of the signal's mean, linearly interpolated between samples.

/// Which crossings of a level count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Crossing {
    /// From below to at-or-above.
    Upward,
    /// Both directions (a sample exactly on the level is on the upper side).
    Both,
}

/// Times at which `s(t)` crosses `level`, linearly interpolated between samples.
pub fn crossings(t: &[f64], s: &[f64], level: f64, which: Crossing) -> Vec<f64> {
    let mut c = Vec::new();
    for k in 1..s.len().min(t.len()) {
        let (a, b) = (s[k - 1] - level, s[k] - level);
        let crossed = match which {
            Crossing::Upward => a < 0.0 && b >= 0.0,
            Crossing::Both => (a < 0.0) != (b < 0.0) && a != b,
        };
        if crossed {
            c.push(t[k - 1] + (t[k] - t[k - 1]) * (-a / (b - a)));
        }
    }
    c
}

fn mean(s: &[f64]) -> f64 {
    s.iter().sum::<f64>() / s.len().max(1) as f64
}

/// Period from the crossings of the mean of `s` in both directions, s: the mean of
/// c[k+2] − c[k] over all k, or 2 (c[1] − c[0]) with two crossings (NaN with fewer).
pub fn period_from_crossings(t: &[f64], s: &[f64]) -> f64 {
    let c = crossings(t, s, mean(s), Crossing::Both);
    match c.len() {
        0 | 1 => f64::NAN,
        2 => 2.0 * (c[1] - c[0]),
        _ => {
            let d: Vec<f64> = c.windows(3).map(|w| w[2] - w[0]).collect();
            d.iter().sum::<f64>() / d.len() as f64
        }
    }
}

/// [`period_from_crossings`] of a trajectory of (t, s) pairs.
pub fn trajectory_period(traj: &[(f64, f64)]) -> f64 {
    let (t, s): (Vec<f64>, Vec<f64>) = traj.iter().copied().unzip();
    period_from_crossings(&t, &s)
}

/// Mean period from successive upward crossings of the mean of `s`: (last − first) /
/// (count − 1), s (NaN with fewer than two crossings).
pub fn period_upward(t: &[f64], s: &[f64]) -> f64 {
    let c = crossings(t, s, mean(s), Crossing::Upward);
    if c.len() < 2 {
        return f64::NAN;
    }
    (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sampled cosine of period 2 s.
    fn cosine(t_end: f64) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..=(t_end * 1000.0) as usize)
            .map(|k| k as f64 * 1e-3)
            .collect();
        let s = t.iter().map(|t| (std::f64::consts::PI * t).cos()).collect();
        (t, s)
    }

    #[test]
    fn periods_of_a_cosine() {
        let (t, s) = cosine(7.0);
        assert!((period_from_crossings(&t, &s) - 2.0).abs() < 1e-3);
        assert!((period_upward(&t, &s) - 2.0).abs() < 1e-3);
        let traj: Vec<(f64, f64)> = t.iter().copied().zip(s.iter().copied()).collect();
        assert_eq!(trajectory_period(&traj), period_from_crossings(&t, &s));
        // Two crossings of the mean (near t = 0.5, 1.5): twice their distance; one: NaN.
        let (t, s) = cosine(1.9);
        let c = crossings(&t, &s, mean(&s), Crossing::Both);
        assert_eq!(c.len(), 2);
        assert!((period_from_crossings(&t, &s) - 2.0 * (c[1] - c[0])).abs() < 1e-15);
        assert!(period_upward(&t, &s).is_nan());
        let (t, s) = cosine(1.0);
        assert!(period_from_crossings(&t, &s).is_nan());
    }

    #[test]
    fn upward_crossings_only_from_below() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let s = [-1.0, 1.0, -1.0, 0.0, 1.0];
        assert_eq!(crossings(&t, &s, 0.0, Crossing::Upward), vec![0.5, 3.0]);
        assert_eq!(crossings(&t, &s, 0.0, Crossing::Both), vec![0.5, 1.5, 3.0]);
    }
}
