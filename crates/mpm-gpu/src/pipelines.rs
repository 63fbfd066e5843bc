//! The compute pipelines: WGSL sources (one file per phase, `shaders/`), each module the
//! shared declarations followed by its phase, and the one bind-group layout they share.

/// Shader sources, concatenated per module.
const COMMON: &str = include_str!("shaders/common.wgsl");
const POLAR: &str = include_str!("shaders/polar.wgsl");
const BIN: &str = include_str!("shaders/bin.wgsl");
const CONTROL: &str = include_str!("shaders/control.wgsl");
const STRESS: &str = include_str!("shaders/stress.wgsl");
const COLLIDERS: &str = include_str!("shaders/colliders.wgsl");
const P2G_GRID: &str = include_str!("shaders/p2g_grid.wgsl");
const G2P: &str = include_str!("shaders/g2p.wgsl");
const WRENCH: &str = include_str!("shaders/wrench.wgsl");
const VON_MISES: &str = include_str!("shaders/von_mises.wgsl");
const CONTACT: &str = include_str!("shaders/contact.wgsl");
const NEO_HOOKEAN: &str = include_str!("shaders/neo_hookean.wgsl");
const STVK: &str = include_str!("shaders/stvk.wgsl");
const SNOW: &str = include_str!("shaders/snow.wgsl");

/// Every pipeline of a step, in dispatch order, plus the wrench reduction.
pub(crate) struct Pipelines {
    pub layout: wgpu::BindGroupLayout,
    pub begin: wgpu::ComputePipeline,
    pub bounds: wgpu::ComputePipeline,
    pub plan: wgpu::ComputePipeline,
    pub clear_bins: wgpu::ComputePipeline,
    pub count: wgpu::ComputePipeline,
    pub scan_local: wgpu::ComputePipeline,
    pub scan_blocks: wgpu::ComputePipeline,
    pub scan_add: wgpu::ComputePipeline,
    pub place: wgpu::ComputePipeline,
    pub sort_bins: wgpu::ComputePipeline,
    /// The particle tool contact's normal pass (dispatched only in that mode).
    pub contact: wgpu::ComputePipeline,
    pub stress: wgpu::ComputePipeline,
    pub p2g_grid: wgpu::ComputePipeline,
    pub g2p: wgpu::ComputePipeline,
    pub finish: wgpu::ComputePipeline,
    pub wrench: wgpu::ComputePipeline,
}

fn storage(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn uniform(binding: u32, dynamic: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: dynamic,
            min_binding_size: None,
        },
        count: None,
    }
}

/// The WGSL of the scene's plugin laws (kind 16 + i for source i) and the generated
/// dispatch the stress and G2P passes call: `gpu_plugin_kirchhoff` (τ = P Fᵀ from the
/// plugin's `plugin_first_piola`) and `gpu_plugin_wave_speed2` (its
/// `plugin_wave_speed2` where it has one, else 0: the rest and geometric bounds only).
/// Each source's names `plugin_…` become `plugin<i>_…`, so two plugins cannot clash.
fn plugin_module(sources: &[std::sync::Arc<str>]) -> Result<String, String> {
    let mut out = String::new();
    let mut tau = String::new();
    let mut wave = String::new();
    for (i, src) in sources.iter().enumerate() {
        if !src.contains("fn plugin_first_piola(") {
            return Err(format!(
                "the plugin WGSL #{i} defines no `fn plugin_first_piola(f: mat3x3<f32>, k: array<f32, 8>) -> mat3x3<f32>`"
            ));
        }
        out.push_str(&src.replace("plugin_", &format!("plugin{i}_")));
        out.push('\n');
        let kind = 16 + i;
        tau.push_str(&format!(
            "    if m.kind == {kind}u {{ p = plugin{i}_first_piola(fm, k); }}\n"
        ));
        if src.contains("fn plugin_wave_speed2(") {
            wave.push_str(&format!(
                "    if m.kind == {kind}u {{ return plugin{i}_wave_speed2(fm, k, m.rho); }}\n"
            ));
        }
    }
    out.push_str(&format!(
        r#"
fn gpu_plugin_constants(m: Mat) -> array<f32, 8> {{
    return array<f32, 8>(m.k0.x, m.k0.y, m.k0.z, m.k0.w, m.k1.x, m.k1.y, m.k1.z, m.k1.w);
}}

fn gpu_plugin_kirchhoff(m: Mat, f: Rows) -> Rows {{
    let fm = transpose(mat3x3f(f.r0, f.r1, f.r2));
    let k = gpu_plugin_constants(m);
    var p = mat3x3f(vec3f(0.0), vec3f(0.0), vec3f(0.0));
{tau}    let t = transpose(p * transpose(fm));
    return Rows(t[0], t[1], t[2]);
}}

fn gpu_plugin_wave_speed2(m: Mat, f: Rows) -> f32 {{
    let fm = transpose(mat3x3f(f.r0, f.r1, f.r2));
    let k = gpu_plugin_constants(m);
{wave}    return 0.0;
}}
"#
    ));
    Ok(out)
}

impl Pipelines {
    /// Builds every pipeline; `plugins` are the WGSL sources of the scene's plugin laws
    /// (an error names what a source lacks, or the compiler's message).
    pub(crate) fn new(
        device: &wgpu::Device,
        plugins: &[std::sync::Arc<str>],
    ) -> Result<Self, String> {
        let plugin = plugin_module(plugins)?;
        let plugin = plugin.as_str();
        let mut entries = vec![uniform(0, false), uniform(1, true), storage(2, true)];
        for b in 3..=17 {
            entries.push(storage(b, b == 7));
        }
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("mpm-gpu"),
            entries: &entries,
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mpm-gpu"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = |name: &str, parts: &[&str]| {
            let src: String = std::iter::once(COMMON)
                .chain(parts.iter().copied())
                .collect::<Vec<_>>()
                .join("\n");
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Wgsl(src.into()),
            })
        };
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let bin = module("bin", &[BIN]);
        let control = module("control", &[CONTROL]);
        let stress = module("stress", &[POLAR, NEO_HOOKEAN, STVK, plugin, STRESS]);
        let contact = module("contact", &[COLLIDERS, CONTACT]);
        let p2g = module("p2g_grid", &[COLLIDERS, P2G_GRID]);
        let g2p = module(
            "g2p",
            &[
                POLAR,
                COLLIDERS,
                VON_MISES,
                SNOW,
                NEO_HOOKEAN,
                STVK,
                plugin,
                G2P,
            ],
        );
        let wrench = module("wrench", &[WRENCH]);
        let pipe = |m: &wgpu::ShaderModule, entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pl),
                module: m,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let pipes = Self {
            begin: pipe(&control, "begin"),
            bounds: pipe(&control, "bounds"),
            plan: pipe(&control, "plan"),
            clear_bins: pipe(&bin, "clear_bins"),
            count: pipe(&bin, "count"),
            scan_local: pipe(&bin, "scan_local"),
            scan_blocks: pipe(&bin, "scan_blocks"),
            scan_add: pipe(&bin, "scan_add"),
            place: pipe(&bin, "place"),
            sort_bins: pipe(&bin, "sort_bins"),
            contact: pipe(&contact, "contact"),
            stress: pipe(&stress, "stress"),
            p2g_grid: pipe(&p2g, "p2g_grid"),
            g2p: pipe(&g2p, "g2p"),
            finish: pipe(&control, "finish"),
            wrench: pipe(&wrench, "wrench"),
            layout,
        };
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(if plugins.is_empty() {
                format!("the GPU solver's shaders do not compile on this adapter: {e}")
            } else {
                format!(
                    "a plugin law's WGSL does not compile (docs/plugins.md, \"A GPU kernel\"): {e}"
                )
            });
        }
        Ok(pipes)
    }
}
