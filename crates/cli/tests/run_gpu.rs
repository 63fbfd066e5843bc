//! `deform run --device gpu`, `deform check --device gpu`: the same files as on the CPU,
//! byte-identical repeat runs, and exit 2 with the scene key for what the GPU refuses.
//! Without a GPU adapter (no Vulkan driver) the tests that need one print why and pass.

mod common;
use common::*;

fn has_adapter() -> bool {
    match deform_mpm_gpu::probe_adapter() {
        Ok(_) => true,
        Err(e) => {
            eprintln!("skipping the GPU test: {e}");
            false
        }
    }
}

fn short_bench(dir: &std::path::Path, extra_sim: &str) {
    let text = scene_text("bench_cube_small.toml");
    let text = replace(&text, "end_time = 0.3", "end_time = 0.003");
    let text = replace(&text, "frame_every = 0.01", "frame_every = 0.002");
    let text = replace(&text, "dir = \"output/bench_cube_small\"", "dir = \"out\"");
    let text = replace(
        &text,
        "solver = \"mpm\"\n",
        &format!("solver = \"mpm\"\n{extra_sim}"),
    );
    std::fs::write(dir.join("scene.toml"), text).unwrap();
}

fn listing(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn gpu_run_writes_the_cpu_files_and_repeats_byte_for_byte() {
    if !has_adapter() {
        return;
    }
    let dir = scratch("run_gpu");
    short_bench(&dir, "");
    let cpu = run_in(&dir, &["run", "scene.toml", "--quiet", "--out", "cpu"]);
    assert!(cpu.status.success(), "{}", stderr(&cpu));
    let g1 = run_in(
        &dir,
        &[
            "run",
            "scene.toml",
            "--quiet",
            "--device",
            "gpu",
            "--out",
            "gpu1",
        ],
    );
    assert!(g1.status.success(), "{}", stderr(&g1));
    let g2 = run_in(
        &dir,
        &[
            "run",
            "scene.toml",
            "--quiet",
            "--device",
            "gpu",
            "--out",
            "gpu2",
        ],
    );
    assert!(g2.status.success(), "{}", stderr(&g2));
    assert_eq!(listing(&dir.join("cpu")), listing(&dir.join("gpu1")));
    let (hc, rc) = read_series(&dir.join("cpu/series.csv"));
    let (hg, rg) = read_series(&dir.join("gpu1/series.csv"));
    assert_eq!(hc, hg, "same columns");
    assert_eq!(rc.len(), rg.len(), "same rows");
    // Free fall (30 steps of 1e-4 s from -1 m/s): the exact discrete answer.
    let last = rg.last().unwrap();
    assert_eq!(last[0], 30.0, "{last:?}");
    let mass = 1000.0 * (1.0f64 / 128.0).powi(3) * 17576.0;
    assert!(
        (last[6] / mass - (-1.0 - last[0] * 1e-4 * 9.81)).abs() < 2e-5,
        "{last:?}"
    );
    let s1 = std::fs::read(dir.join("gpu1/series.csv")).unwrap();
    let s2 = std::fs::read(dir.join("gpu2/series.csv")).unwrap();
    assert_eq!(s1, s2, "byte-identical series.csv");
    let summary = read_summary(&dir.join("gpu1"));
    assert_eq!(summary["precision"], "f32");
}

#[test]
fn scene_device_key_selects_the_gpu_and_the_flag_overrides_it() {
    let dir = scratch("run_gpu_key");
    // A law without a GPU kernel (neo-hookean-j; neo-hookean has one since 2026-12-17):
    // refused when the scene asks for the GPU (exit 2, the key named), accepted on the
    // CPU with --device cpu.
    short_bench(&dir, "device = \"gpu\"\n");
    let text = std::fs::read_to_string(dir.join("scene.toml")).unwrap();
    let text = replace(
        &text,
        "model = \"fixed-corotated\"",
        "model = \"neo-hookean-j\"",
    );
    std::fs::write(dir.join("scene.toml"), text).unwrap();
    let out = run_in(&dir, &["run", "scene.toml", "--quiet"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let e = stderr(&out);
    assert!(
        e.contains("`material.cube.model`") && e.contains("`neo-hookean-j` has no GPU kernel"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
    let cpu = run_in(
        &dir,
        &[
            "run",
            "scene.toml",
            "--quiet",
            "--device",
            "cpu",
            "--out",
            "c",
        ],
    );
    assert!(cpu.status.success(), "{}", stderr(&cpu));
}

#[test]
fn bad_gpu_input_exits_2_with_the_key() {
    let dir = scratch("run_gpu_bad");
    short_bench(&dir, "precision = \"f64\"\n");
    let out = run_in(&dir, &["run", "scene.toml", "--quiet", "--device", "gpu"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("`simulation.precision`"),
        "{}",
        stderr(&out)
    );
    let sph = scenes_dir().join("cantilever.toml");
    let out = run_in(
        &dir,
        &["run", sph.to_str().unwrap(), "--quiet", "--device", "gpu"],
    );
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("`simulation.solver`"),
        "{}",
        stderr(&out)
    );
    let out = deform()
        .current_dir(&dir)
        .env("DEFORM_GPU_ADAPTER", "no-such-adapter-anywhere")
        .args(["run", "scene.toml", "--quiet", "--device", "gpu"])
        .output()
        .unwrap();
    // (The f64 key is refused before any adapter is looked for.)
    assert_eq!(out.status.code(), Some(2));
    short_bench(&dir, "");
    let out = deform()
        .current_dir(&dir)
        .env("DEFORM_GPU_ADAPTER", "no-such-adapter-anywhere")
        .args(["run", "scene.toml", "--quiet", "--device", "gpu"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("no GPU adapter found"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn check_names_the_adapter_its_limits_and_the_fit() {
    if !has_adapter() {
        return;
    }
    let dir = scratch("check_gpu");
    short_bench(&dir, "");
    let out = run_in(&dir, &["check", "scene.toml", "--device", "gpu"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(s.contains("gpu: adapter `"), "{s}");
    assert!(s.contains("maxStorageBufferBindingSize"), "{s}");
    assert!(s.contains("fits: yes"), "{s}");
}
