//! [`ViaF64`]: a `Material<f32>` that evaluates a `Material<f64>` law, for laws that
//! exist in double precision only (a plugin behind the C ABI, which passes `f64`).

use super::{Material, MaterialError, PlasticState};
use crate::math::{Mat3, Mat9};

/// `Material<f32>` of an `f64` law: every call widens its arguments to `f64` (a batch in
/// a per-thread scratch, one call of the law per batch) and rounds the results to
/// `f32`; the law's flags, bound and recorded error are its own. The plugin host's
/// `create_f32` returns its laws through it.
pub struct ViaF64<M>(pub M);

/// Per-thread f64 scratch of the f32 path: (F, dF, P, Ψ).
type Scratch = (Vec<Mat3<f64>>, Vec<Mat3<f64>>, Vec<Mat3<f64>>, Vec<f64>);

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new(), Vec::new(), Vec::new())) };
}

thread_local! {
    /// Per-thread f64 plastic states of the f32 path.
    static STATES: std::cell::RefCell<Vec<PlasticState<f64>>> = const { std::cell::RefCell::new(Vec::new()) };
}

fn widen(src: &[Mat3<f32>], dst: &mut Vec<Mat3<f64>>) {
    dst.clear();
    dst.extend(src.iter().map(|m| m.map(|x| x as f64)));
}

impl<M: Material<f64>> Material<f32> for ViaF64<M> {
    fn energy_density(&self, f: &Mat3<f32>) -> f32 {
        Material::<f64>::energy_density(&self.0, &f.map(|x| x as f64)) as f32
    }
    fn first_piola(&self, f: &Mat3<f32>) -> Mat3<f32> {
        Material::<f64>::first_piola(&self.0, &f.map(|x| x as f64)).map(|x| x as f32)
    }
    fn first_piola_differential(&self, f: &Mat3<f32>, df: &Mat3<f32>) -> Mat3<f32> {
        Material::<f64>::first_piola_differential(
            &self.0,
            &f.map(|x| x as f64),
            &df.map(|x| x as f64),
        )
        .map(|x| x as f32)
    }
    fn tangent(&self, f: &Mat3<f32>) -> Mat9<f32> {
        Material::<f64>::tangent(&self.0, &f.map(|x| x as f64)).map(|x| x as f32)
    }
    fn p_wave_modulus(&self) -> f32 {
        Material::<f64>::p_wave_modulus(&self.0) as f32
    }
    fn take_error(&self) -> Option<MaterialError> {
        Material::<f64>::take_error(&self.0)
    }
    fn stress_bound(&self) -> Option<f32> {
        Material::<f64>::stress_bound(&self.0).map(|b| b as f32)
    }
    fn invertible(&self) -> bool {
        Material::<f64>::invertible(&self.0)
    }
    fn has_plasticity(&self) -> bool {
        Material::<f64>::has_plasticity(&self.0)
    }
    fn plastic_return(
        &self,
        fe_trial: &Mat3<f32>,
        state: &PlasticState<f32>,
    ) -> Option<(Mat3<f32>, PlasticState<f32>)> {
        let s = PlasticState {
            plastic_strain: state.plastic_strain as f64,
            volume_ratio: state.volume_ratio as f64,
        };
        Material::<f64>::plastic_return(&self.0, &fe_trial.map(|x| x as f64), &s).map(|(f, s)| {
            (
                f.map(|x| x as f32),
                PlasticState {
                    plastic_strain: s.plastic_strain as f32,
                    volume_ratio: s.volume_ratio as f32,
                },
            )
        })
    }
    fn energy_density_batch(&self, f: &[Mat3<f32>], out: &mut [f32]) {
        SCRATCH.with_borrow_mut(|(a, _, _, e)| {
            widen(f, a);
            e.clear();
            e.resize(f.len(), 0.0);
            Material::<f64>::energy_density_batch(&self.0, a, e);
            out.iter_mut()
                .zip(e.iter())
                .for_each(|(o, x)| *o = *x as f32);
        })
    }
    fn first_piola_batch(&self, f: &[Mat3<f32>], out: &mut [Mat3<f32>]) {
        SCRATCH.with_borrow_mut(|(a, _, c, _)| {
            widen(f, a);
            c.clear();
            c.resize(f.len(), Mat3::zeros());
            Material::<f64>::first_piola_batch(&self.0, a, c);
            out.iter_mut()
                .zip(c.iter())
                .for_each(|(o, x)| *o = x.map(|v| v as f32));
        })
    }
    fn first_piola_differential_batch(
        &self,
        f: &[Mat3<f32>],
        df: &[Mat3<f32>],
        out: &mut [Mat3<f32>],
    ) {
        SCRATCH.with_borrow_mut(|(a, b, c, _)| {
            widen(f, a);
            widen(df, b);
            c.clear();
            c.resize(f.len(), Mat3::zeros());
            Material::<f64>::first_piola_differential_batch(&self.0, a, b, c);
            out.iter_mut()
                .zip(c.iter())
                .for_each(|(o, x)| *o = x.map(|v| v as f32));
        })
    }
    fn plastic_return_batch(&self, fe: &mut [Mat3<f32>], state: &mut [PlasticState<f32>]) -> usize {
        if !Material::<f64>::has_plasticity(&self.0) {
            return 0;
        }
        // One call for the batch through the f64 path, which on failure records the
        // error and sets Fe to NaN (so the failure reaches the solver's guards as in
        // f64; a particle that does not flow keeps its f32 values exactly).
        SCRATCH.with_borrow_mut(|(a, _, _, _)| {
            STATES.with_borrow_mut(|s64| {
                widen(fe, a);
                s64.clear();
                s64.extend(state.iter().map(|s| PlasticState {
                    plastic_strain: s.plastic_strain as f64,
                    volume_ratio: s.volume_ratio as f64,
                }));
                let flowed = Material::<f64>::plastic_return_batch(&self.0, a, s64);
                for ((f, s), (a, b)) in fe
                    .iter_mut()
                    .zip(state.iter_mut())
                    .zip(a.iter().zip(s64.iter()))
                {
                    *f = a.map(|v| v as f32);
                    s.plastic_strain = b.plastic_strain as f32;
                    s.volume_ratio = b.volume_ratio as f32;
                }
                flowed
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ψ = |F|², P = 2F, with a stress bound and plasticity that halves Fe.
    struct Toy;

    impl Material<f64> for Toy {
        fn energy_density(&self, f: &Mat3<f64>) -> f64 {
            f.norm_squared()
        }
        fn first_piola(&self, f: &Mat3<f64>) -> Mat3<f64> {
            f * 2.0
        }
        fn first_piola_differential(&self, _f: &Mat3<f64>, df: &Mat3<f64>) -> Mat3<f64> {
            df * 2.0
        }
        fn p_wave_modulus(&self) -> f64 {
            3.0
        }
        fn stress_bound(&self) -> Option<f64> {
            Some(7.0)
        }
        fn has_plasticity(&self) -> bool {
            true
        }
        fn plastic_return(
            &self,
            fe: &Mat3<f64>,
            state: &PlasticState<f64>,
        ) -> Option<(Mat3<f64>, PlasticState<f64>)> {
            Some((
                fe * 0.5,
                PlasticState {
                    plastic_strain: state.plastic_strain + 1.0,
                    volume_ratio: state.volume_ratio,
                },
            ))
        }
    }

    #[test]
    fn an_f64_law_in_f32_rounds_its_results() {
        let law = ViaF64(Toy);
        let f = Mat3::<f32>::new(1.1, 0.1, 0.0, 0.0, 0.9, 0.2, 0.0, 0.0, 1.3);
        let f64_of = f.map(|x| x as f64);
        assert_eq!(law.energy_density(&f), Toy.energy_density(&f64_of) as f32);
        assert_eq!(law.first_piola(&f), (f64_of * 2.0).map(|x| x as f32));
        let mut out = [Mat3::zeros(); 2];
        law.first_piola_batch(&[f, f * 2.0], &mut out);
        assert_eq!(out[1], (f64_of * 4.0).map(|x| x as f32));
        let mut e = [0.0f32; 2];
        law.energy_density_batch(&[f, f], &mut e);
        assert_eq!(e, [law.energy_density(&f); 2]);
        assert_eq!(
            (
                law.p_wave_modulus(),
                law.stress_bound(),
                law.has_plasticity()
            ),
            (3.0, Some(7.0), true)
        );
        let mut fe = [f];
        let mut st = [PlasticState {
            plastic_strain: 0.0f32,
            volume_ratio: 1.0,
        }];
        assert_eq!(law.plastic_return_batch(&mut fe, &mut st), 1);
        assert_eq!((fe[0], st[0].plastic_strain), (f * 0.5, 1.0));
    }
}
