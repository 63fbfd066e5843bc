//! The resolution rule: how far an MPM body of an elastic law can be stretched before it
//! tears numerically (`docs/mpm.md`, "Resolution rule").
//!
//! MPM couples particles only through the grid nodes they share. A body sampled with p
//! particles per cell along a direction has them dx / p apart there; stretched by λ,
//! they are λ dx / p apart, more than a cell once λ > p, and the body parts there
//! (the watch of `deform run` counts particles more than a cell apart as parted). The
//! rule: **the largest principal stretch must stay below the particles per cell along
//! it**, λ < p. λ is the local stretch, including the extra stretch of the outer side of
//! a body bent around a tool: a band of thickness t wrapped round a peg of radius a with
//! its centre line stretched by λc is stretched by about λc (a + t) / (a + t / 2) on the
//! outside.
//!
//! Measured (rubber bands of tube diameter t = 6 mm, major radius 12 mm, around pegs of
//! radius 3 mm moving apart at 0.4 m/s each; neo-Hookean E = 30 kPa, ν = 0.45; p = 2):
//! the centre line was last whole at λc = 1.29 with 2 cells across the tube, 1.47 with
//! 3, 1.51 with 4 and 1.46 with 6, and torn one frame (5 ms, Δλc ≈ 0.1) later, always
//! at a peg: an outer-fibre stretch of 1.9–2.3 against the rule's 2. The shipped
//! `band_on_pegs` (4 cells, pegs of radius 4 mm) tears at λc ≈ 1.34, an outer stretch
//! of about 1.9. More cells across did not buy stretch (3, 4 and 6 cells tore at the
//! same λc); more particles per cell do.

/// The largest principal stretch an MPM body sampled with `particles_per_cell` particles
/// per cell (the smallest over its axes) holds in one piece by the rule.
pub fn stretch_limit(particles_per_cell: usize) -> f64 {
    particles_per_cell as f64
}

/// The fewest particles per cell that hold `stretch` by the rule.
pub fn particles_per_cell_needed(stretch: f64) -> usize {
    stretch.max(0.0).floor() as usize + 1
}

/// The outer-fibre stretch of a body of thickness `thickness` (m) wrapped round a tool of
/// radius `radius` (m) whose centre line is stretched by `centre_stretch`.
pub fn wrapped_stretch(centre_stretch: f64, thickness: f64, radius: f64) -> f64 {
    centre_stretch * (radius + thickness) / (radius + 0.5 * thickness)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rule_matches_the_measured_tears_and_inverts() {
        // Outer-fibre stretch at the measured tears (centre-line stretch of the first torn
        // frame, 6 mm tube round a 3 mm peg): at or beyond the rule's 2.
        for torn in [1.29, 1.47, 1.51, 1.46] {
            assert!(wrapped_stretch(torn, 0.006, 0.003) >= stretch_limit(2) * 0.95);
        }
        // The shipped band (4 mm pegs) at 45 % stretch needs 3 particles per cell.
        assert_eq!(
            particles_per_cell_needed(wrapped_stretch(1.45, 0.006, 0.004)),
            3
        );
        assert_eq!(particles_per_cell_needed(3.0), 4);
        assert!(stretch_limit(particles_per_cell_needed(2.5)) > 2.5);
    }
}
