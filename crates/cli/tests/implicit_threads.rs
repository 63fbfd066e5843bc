//! Implicit SPH is bit-identical across thread counts (issue 13): the cantilever (at
//! 0.1 m spacing) for a few steps on 1 and on 2 threads, by Newton, Newton with a reused factor and the
//! quasi-Newton method, gives the same `series.csv` in every column, byte for byte.

mod common;
use common::*;

#[test]
fn implicit_sph_series_are_the_same_on_one_and_two_threads() {
    let dir = scratch("implicit-threads");
    let base = scene_text("cantilever.toml");
    let base = replace(&base, "end_time = 2.0", "end_time = 0.016");
    let base = replace(&base, "frame_every = 0.05", "frame_every = 0.008");
    // 0.1 m spacing (39 × 5 × 5 = 975 particles): the same beam, a short test.
    let base = replace(&base, "spacing = 0.05", "spacing = 0.1");
    let base = replace(&base, "min = [3.35, -1.0, -1.0]", "min = [3.3, -1.0, -1.0]");
    for (name, solver) in [
        (
            "newton",
            "nonlinear_solver = \"newton\"\nnewton_tolerance = 1e-6",
        ),
        (
            "newton-reused",
            "nonlinear_solver = \"newton\"\nreuse_factorisation = true\nnewton_tolerance = 1e-6",
        ),
        (
            "quasi-newton",
            "nonlinear_solver = \"quasi-newton\"\nnewton_tolerance = 0.01",
        ),
    ] {
        let text = replace(
            &base,
            "nonlinear_solver = \"quasi-newton\"\nnewton_tolerance = 0.01",
            solver,
        );
        let text = replace(&text, "[sph]", "[sph]\nhourglass = 0.1");
        std::fs::write(dir.join(format!("{name}.toml")), text).unwrap();
        let mut series = Vec::new();
        for threads in ["1", "2"] {
            let out_dir = format!("{name}-{threads}");
            let out = run_in(
                &dir,
                &[
                    "run",
                    &format!("{name}.toml"),
                    "--quiet",
                    "--threads",
                    threads,
                    "--out",
                    &out_dir,
                ],
            );
            assert!(
                out.status.success(),
                "{name} on {threads}: {}",
                stderr(&out)
            );
            series.push(std::fs::read_to_string(dir.join(&out_dir).join("series.csv")).unwrap());
        }
        let (a, b) = (&series[0], &series[1]);
        assert_eq!(a.lines().count(), 9, "{name}: 8 steps and the header");
        for (k, (la, lb)) in a.lines().zip(b.lines()).enumerate() {
            assert_eq!(la, lb, "{name}: row {k} differs between 1 and 2 threads");
        }
        // The energies were exercised (the beam bends under gravity).
        let (h, rows) = read_series(&dir.join(format!("{name}-1")).join("series.csv"));
        let e = h.iter().position(|c| c == "elastic_energy").unwrap();
        assert!(rows.last().unwrap()[e] > 0.0, "{name}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
