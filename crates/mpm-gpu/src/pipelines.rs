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

impl Pipelines {
    pub(crate) fn new(device: &wgpu::Device) -> Self {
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
        let bin = module("bin", &[BIN]);
        let control = module("control", &[CONTROL]);
        let stress = module("stress", &[POLAR, NEO_HOOKEAN, STVK, STRESS]);
        let contact = module("contact", &[COLLIDERS, CONTACT]);
        let p2g = module("p2g_grid", &[COLLIDERS, P2G_GRID]);
        let g2p = module(
            "g2p",
            &[POLAR, COLLIDERS, VON_MISES, SNOW, NEO_HOOKEAN, STVK, G2P],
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
        Self {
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
        }
    }
}
