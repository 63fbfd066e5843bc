//! Cantilever (static, vs Euler–Bernoulli) and clamped bar (frequencies vs the reference
//! 3D FE references) for the first- and second-order discretisations.
use deform_cli::sph_studies::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).map(String::as_str).unwrap_or("cantilever");
    let setups = [
        ("first-order α 0.1", BeamSetup::first_order(0.1)),
        ("second-order α 0.1", BeamSetup::second_order(0.1)),
        ("second-order α 0", BeamSetup::second_order(0.0)),
        (
            "second-order, 3 clamp layers",
            BeamSetup {
                face_clamp: false,
                ..BeamSetup::second_order(0.1)
            },
        ),
        (
            "second-order, face clamp, no fixed energy",
            BeamSetup {
                fixed_energy: false,
                ..BeamSetup::second_order(0.1)
            },
        ),
    ];
    for (name, setup) in setups {
        let t = std::time::Instant::now();
        match what {
            "cantilever" => {
                for n in [2usize, 3, 4, 5] {
                    let t = std::time::Instant::now();
                    match cantilever_static_with(1.0, 0.1, n, &setup) {
                        Ok((d, eb)) => println!(
                            "{name}: n {n}: tip {d:.5} EB {eb:.5} {:+.2} % ({:.1} s)",
                            (d / eb - 1.0) * 100.0,
                            t.elapsed().as_secs_f64()
                        ),
                        Err(e) => println!("{name}: n {n}: {e}"),
                    }
                }
            }
            "bend" => {
                let f = clamped_bar_with(true, 5e-5, &setup).unwrap();
                println!(
                    "{name}: bending {f:.4} Hz {:+.2} % vs 1.0182 ({:.1} s)",
                    (f / 1.0182 - 1.0) * 100.0,
                    t.elapsed().as_secs_f64()
                );
            }
            _ => {
                let f = clamped_bar_with(false, 5e-5, &setup).unwrap();
                println!(
                    "{name}: longitudinal {f:.3} Hz {:+.2} % vs 15.855 ({:.1} s)",
                    (f / 15.855 - 1.0) * 100.0,
                    t.elapsed().as_secs_f64()
                );
            }
        }
    }
}
