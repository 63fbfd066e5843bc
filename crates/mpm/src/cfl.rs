//! The CFL time-step limit dt ≤ c_cfl dx / (c_wave + |v|max), with the largest
//! P-wave speed c_wave = sqrt(M / ρ) over the materials in use.

/// The stable time step, s.
pub(crate) fn stable_dt(cfl: f64, dx: f64, c_wave: f64, vmax: f64) -> f64 {
    cfl * dx / (c_wave + vmax).max(f64::MIN_POSITIVE)
}

#[cfg(test)]
mod tests {
    #[test]
    fn bench_cube_limit() {
        // E = 1e5, ν = 0.3, ρ = 1000: M = λ + 2μ = 134 615 Pa, c = 11.60 m/s.
        let (mu, la) = (1e5 / 2.6, 1e5 * 0.3 / (1.3 * 0.4));
        let c = ((la + 2.0 * mu) / 1000.0f64).sqrt();
        let dt = super::stable_dt(0.5, 1.0 / 64.0, c, 1.0);
        assert!((dt - 0.5 / 64.0 / (c + 1.0)).abs() < 1e-18 && dt > 1e-4);
    }
}
