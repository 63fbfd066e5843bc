//! ns per evaluation of P(F) and dP(F)[dF] for every built-in model, through the
//! registry's batched entry points (one dynamic call per batch of 1024, the loop inside
//! monomorphised: the path a solver takes). f64 for all, f32 for two. Divide the
//! reported time per iteration by 1024 (criterion also prints elements/s).
//!
//! `cargo bench -p deform-materials --bench materials`

#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use deform_core::material::conformance::{GradientRange, Rng};
use deform_core::material::{FactoryScalar, PlasticState};
use deform_core::math::{cast_mat3, Mat3};

const N: usize = 1024;

fn inputs<T: deform_core::Real>() -> (Vec<Mat3<T>>, Vec<Mat3<T>>) {
    let mut rng = Rng::new(42);
    let range = GradientRange {
        min_stretch: 0.7,
        max_stretch: 1.4,
        min_gap: 0.0,
    };
    let f = (0..N)
        .map(|_| cast_mat3(&rng.gradient(&range, false)))
        .collect();
    let df = (0..N).map(|_| cast_mat3(&rng.direction())).collect();
    (f, df)
}

fn bench_models<T: FactoryScalar>(c: &mut Criterion, precision: &str, only: Option<&[&str]>) {
    let registry = deform_materials::registry();
    let (f, df) = inputs::<T>();
    let mut out = vec![Mat3::<T>::zeros(); N];
    let mut group = c.benchmark_group(format!("materials-{precision}"));
    group.throughput(Throughput::Elements(N as u64));
    for s in deform_materials::samples() {
        let plastic = s.plastic.is_some();
        let keep = match only {
            Some(names) => names.contains(&s.label.as_str()),
            None => !plastic || s.model == "neo-hookean",
        };
        if !keep || s.label.contains("(E, nu)") {
            continue;
        }
        let law = registry.create::<T>(s.model, s.params.clone()).unwrap();
        if plastic {
            // One plastic return per particle (most trial states flow at these strains).
            let mut state = vec![PlasticState::<T>::default(); N];
            group.bench_function(format!("{}/plastic_return", s.label), |b| {
                b.iter(|| {
                    let mut fe = f.clone();
                    black_box(law.plastic_return_batch(&mut fe, &mut state))
                })
            });
            continue;
        }
        group.bench_function(format!("{}/P", s.label), |b| {
            b.iter(|| law.first_piola_batch(black_box(&f), &mut out))
        });
        group.bench_function(format!("{}/dP", s.label), |b| {
            b.iter(|| law.first_piola_differential_batch(black_box(&f), black_box(&df), &mut out))
        });
    }
    group.finish();
}

fn all(c: &mut Criterion) {
    bench_models::<f64>(c, "f64", None);
    bench_models::<f32>(c, "f32", Some(&["fixed-corotated", "neo-hookean"]));
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_millis(800))
        .sample_size(20);
    targets = all
}
criterion_main!(benches);
