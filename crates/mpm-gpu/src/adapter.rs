//! Choosing a GPU adapter and opening a device on it.
//!
//! The first adapter wgpu lists on the Vulkan, Metal and DX12 backends is taken
//! (discrete before integrated before CPU drivers such as Mesa's lavapipe), or the first
//! whose name contains `DEFORM_GPU_ADAPTER` when that variable is set. The device asks
//! for the adapter's own limits, so every buffer the adapter allows can be used.

use crate::error::GpuError;
use crate::layout::{Footprint, StepIn};

/// Storage buffers one shader stage binds (`shaders/common.wgsl`).
pub const STORAGE_BUFFERS: u32 = 16;

/// What `deform check` reports about an adapter.
#[derive(Clone, Debug)]
pub struct AdapterReport {
    /// Adapter name (e.g. `llvmpipe (LLVM 15.0.6, 256 bits)`, `NVIDIA H100 80GB HBM3`).
    pub name: String,
    /// Backend (Vulkan, Metal, Dx12).
    pub backend: String,
    /// Discrete, integrated, CPU, ….
    pub device_type: String,
    /// Driver and its version.
    pub driver: String,
    /// maxStorageBufferBindingSize, bytes.
    pub max_storage_buffer_binding_size: u64,
    /// maxBufferSize, bytes.
    pub max_buffer_size: u64,
    /// maxStorageBuffersPerShaderStage.
    pub max_storage_buffers_per_shader_stage: u32,
    /// maxComputeWorkgroupsPerDimension.
    pub max_compute_workgroups_per_dimension: u32,
    /// maxComputeInvocationsPerWorkgroup.
    pub max_compute_invocations_per_workgroup: u32,
}

impl AdapterReport {
    /// Why `footprint` does not fit, or `None` when it does.
    pub fn does_not_fit(&self, f: &Footprint) -> Option<String> {
        let largest = f.largest_buffer();
        if largest > self.max_storage_buffer_binding_size {
            return Some(format!(
                "its largest buffer takes {} MiB, above the adapter's maxStorageBufferBindingSize of {} MiB",
                largest >> 20,
                self.max_storage_buffer_binding_size >> 20
            ));
        }
        if largest > self.max_buffer_size {
            return Some(format!(
                "its largest buffer takes {} MiB, above the adapter's maxBufferSize of {} MiB",
                largest >> 20,
                self.max_buffer_size >> 20
            ));
        }
        None
    }
}

/// An open device.
pub struct GpuContext {
    /// The adapter's facts.
    pub report: AdapterReport,
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    /// minUniformBufferOffsetAlignment, bytes.
    pub(crate) uniform_align: u32,
}

fn pick_adapter() -> Result<wgpu::Adapter, GpuError> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::VULKAN | wgpu::Backends::METAL | wgpu::Backends::DX12,
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    });
    let mut adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    let rank = |a: &wgpu::Adapter| match a.get_info().device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    };
    adapters.sort_by_key(rank);
    let wanted = std::env::var("DEFORM_GPU_ADAPTER")
        .ok()
        .filter(|s| !s.is_empty());
    let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
    let chosen = match &wanted {
        Some(w) => adapters
            .into_iter()
            .find(|a| a.get_info().name.to_lowercase().contains(&w.to_lowercase())),
        None => adapters.into_iter().next(),
    };
    chosen.ok_or_else(|| GpuError::NoAdapter {
        why: match wanted {
            Some(w) => format!("DEFORM_GPU_ADAPTER = `{w}` matches none of {:?}", names),
            None => "wgpu lists no Vulkan, Metal or DX12 adapter".into(),
        },
    })
}

fn report(a: &wgpu::Adapter) -> AdapterReport {
    let info = a.get_info();
    let l = a.limits();
    AdapterReport {
        name: info.name,
        backend: format!("{:?}", info.backend),
        device_type: format!("{:?}", info.device_type),
        driver: format!("{} {}", info.driver, info.driver_info)
            .trim()
            .to_string(),
        max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
        max_buffer_size: l.max_buffer_size,
        max_storage_buffers_per_shader_stage: l.max_storage_buffers_per_shader_stage,
        max_compute_workgroups_per_dimension: l.max_compute_workgroups_per_dimension,
        max_compute_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
    }
}

/// The adapter that would be used, without opening a device.
pub fn probe_adapter() -> Result<AdapterReport, GpuError> {
    let a = pick_adapter()?;
    let r = report(&a);
    check_limits(&r)?;
    Ok(r)
}

fn check_limits(r: &AdapterReport) -> Result<(), GpuError> {
    let need = |what: &'static str, have: u64, need: u64| {
        if have < need {
            Err(GpuError::MissingLimit {
                adapter: r.name.clone(),
                what,
                have: have.to_string(),
                need: format!("at least {need}"),
            })
        } else {
            Ok(())
        }
    };
    need(
        "maxStorageBuffersPerShaderStage",
        r.max_storage_buffers_per_shader_stage as u64,
        STORAGE_BUFFERS as u64,
    )?;
    need(
        "maxComputeInvocationsPerWorkgroup",
        r.max_compute_invocations_per_workgroup as u64,
        256,
    )?;
    need(
        "maxComputeWorkgroupsPerDimension",
        r.max_compute_workgroups_per_dimension as u64,
        65_535,
    )?;
    Ok(())
}

impl GpuContext {
    /// Opens the chosen adapter's device.
    pub fn open() -> Result<Self, GpuError> {
        let adapter = pick_adapter()?;
        let report = report(&adapter);
        check_limits(&report)?;
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("deform-mpm-gpu"),
            required_features: wgpu::Features::empty(),
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| GpuError::Device {
            adapter: report.name.clone(),
            why: e.to_string(),
        })?;
        let uniform_align = limits.min_uniform_buffer_offset_alignment.max(16);
        debug_assert!(std::mem::size_of::<StepIn>() <= 1024);
        Ok(Self {
            report,
            device,
            queue,
            uniform_align,
        })
    }
}
