//! FFI cost of a plugin law: P over 10⁵ deformation gradients through the dynamic
//! plugin (`libmooney_rivlin.so`, one C call per batch) against the statically linked
//! crate (one dynamic-dispatch call per batch, as solvers make), and the concrete type
//! called directly. Run: `cargo bench -p deform-plugin-testkit --bench plugin_ffi`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use deform_core::material::conformance::{GradientRange, Rng};
use deform_core::material::{MaterialRegistry, Params};
use deform_core::math::Mat3;
use deform_core::plugin::MaterialPlugin;
use deform_core::Material;
use deform_scene::plugin::LoadPlugins;

const N: usize = 100_000;

fn params() -> Params {
    Params::new()
        .with("c10", 30.0)
        .with("c01", 12.0)
        .with("kappa", 900.0)
}

fn bench(c: &mut Criterion) {
    let mut rng = Rng::new(1);
    let range = GradientRange {
        min_stretch: 0.5,
        max_stretch: 2.0,
        min_gap: 0.0,
    };
    let fs: Vec<Mat3<f64>> = (0..N).map(|_| rng.gradient(&range, false)).collect();
    let mut out = vec![Mat3::zeros(); N];

    let mut reg = MaterialRegistry::new();
    reg.load_plugin(deform_plugin_testkit::cdylib("mooney-rivlin"))
        .expect("load plugin");
    let dynamic = reg.create::<f64>("mooney-rivlin", params()).unwrap();
    let mut linked_reg = MaterialRegistry::new();
    linked_reg.register(mooney_rivlin::factory()).unwrap();
    let linked = linked_reg.create::<f64>("mooney-rivlin", params()).unwrap();
    let concrete = mooney_rivlin::Plugin::create::<f64>(params()).unwrap();

    // Paired measurement, robust to a machine whose load drifts: alternate the two
    // batches and take the median of the per-round time ratios.
    let mut ratios: Vec<f64> = (0..15)
        .map(|_| {
            let t = std::time::Instant::now();
            dynamic.first_piola_batch(black_box(&fs), black_box(&mut out));
            let td = t.elapsed().as_secs_f64();
            let t = std::time::Instant::now();
            linked.first_piola_batch(black_box(&fs), black_box(&mut out));
            td / t.elapsed().as_secs_f64()
        })
        .collect();
    ratios.sort_by(f64::total_cmp);
    eprintln!(
        "paired ratio dynamic/static, P over 1e5 F: median {:.3} (min {:.3}, max {:.3}, 15 rounds)",
        ratios[7], ratios[0], ratios[14]
    );

    let mut g = c.benchmark_group("first_piola_1e5");
    g.throughput(Throughput::Elements(N as u64));
    g.sample_size(20);
    g.bench_function("dynamic_plugin", |b| {
        b.iter(|| dynamic.first_piola_batch(black_box(&fs), black_box(&mut out)))
    });
    g.bench_function("static_dyn_material", |b| {
        b.iter(|| linked.first_piola_batch(black_box(&fs), black_box(&mut out)))
    });
    g.bench_function("static_concrete", |b| {
        b.iter(|| concrete.first_piola_batch(black_box(&fs), black_box(&mut out)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
