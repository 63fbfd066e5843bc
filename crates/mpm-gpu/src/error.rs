//! Why the GPU backend cannot run a scene or an adapter.

/// A GPU backend failure: every variant says what and, for scene input, where.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter (no Vulkan/Metal/DX12 driver, or none matching `DEFORM_GPU_ADAPTER`).
    #[error("no GPU adapter found ({why}); on Linux without a GPU install Mesa's CPU Vulkan driver (Debian package `mesa-vulkan-drivers`), or run with --device cpu")]
    NoAdapter {
        /// What was tried.
        why: String,
    },
    /// The adapter lacks a limit or feature the solver needs.
    #[error("GPU adapter `{adapter}`: {what} is {have}, the GPU solver needs {need}")]
    MissingLimit {
        /// Adapter name.
        adapter: String,
        /// The limit or feature.
        what: &'static str,
        /// What the adapter has.
        have: String,
        /// What is needed.
        need: String,
    },
    /// The device could not be created.
    #[error("GPU adapter `{adapter}`: cannot create a device: {why}")]
    Device {
        /// Adapter name.
        adapter: String,
        /// The driver's message.
        why: String,
    },
    /// The scene needs more GPU memory than the adapter allows.
    #[error("{origin}: `{key}`: {what}")]
    TooLarge {
        /// Scene file.
        origin: String,
        /// The scene key that sets the size.
        key: String,
        /// What does not fit.
        what: String,
    },
    /// Something in the scene has no GPU implementation.
    #[error("{location}: `{key}`: {what} (run it with --device cpu)")]
    Unsupported {
        /// file:line:column (or the file alone).
        location: String,
        /// The scene key.
        key: String,
        /// What is not supported.
        what: String,
    },
    /// The scene could not be built at all (the CPU solver's own checks).
    #[error(transparent)]
    Scene(#[from] deform_mpm::scene::SceneBuildError),
    /// The driver reported an error (validation, lost device, out of memory).
    #[error("GPU error: {0}")]
    Driver(String),
}
