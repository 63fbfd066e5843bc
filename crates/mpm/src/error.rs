//! Errors of building a solver (a step reports `deform_core::solver::StepError`).

use deform_core::collider::ColliderError;

/// Why [`crate::MpmSolver::new`] refused its input.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MpmError {
    /// A parameter is out of range.
    #[error("invalid MPM parameter `{name}`: {why}")]
    InvalidParam {
        /// Parameter name (as in `MpmParams`).
        name: &'static str,
        /// What is wrong.
        why: String,
    },
    /// A material group is invalid.
    #[error("material `{name}`: {why}")]
    InvalidMaterial {
        /// Material name.
        name: String,
        /// What is wrong.
        why: String,
    },
    /// A body refers to a material index that does not exist.
    #[error("body {body} uses material index {material}, but only {count} materials are given")]
    UnknownMaterial {
        /// Body index.
        body: usize,
        /// Its material index.
        material: usize,
        /// Number of materials.
        count: usize,
    },
    /// A body's description is invalid (volumes, velocities, F).
    #[error("body {body}: {why}")]
    InvalidBody {
        /// Body index.
        body: usize,
        /// What is wrong.
        why: String,
    },
    /// A particle starts outside the domain.
    #[error(
        "body {body}: particle {index} at {position:?} is outside the domain [{min:?}, {max:?}]"
    )]
    OutsideDomain {
        /// Body index.
        body: usize,
        /// Particle index within the body.
        index: usize,
        /// Its position, m.
        position: [f64; 3],
        /// Domain lower corner, m.
        min: [f64; 3],
        /// Domain upper corner, m.
        max: [f64; 3],
    },
    /// An invalid collider.
    #[error(transparent)]
    Collider(#[from] ColliderError),
    /// A probe region is empty or inverted.
    #[error("probe `{name}`: {why}")]
    InvalidProbe {
        /// Probe name.
        name: String,
        /// What is wrong.
        why: String,
    },
    /// The private thread pool could not be created.
    #[error("could not create a thread pool of {threads} threads: {why}")]
    ThreadPool {
        /// Requested threads.
        threads: usize,
        /// The OS's reason.
        why: String,
    },
}
