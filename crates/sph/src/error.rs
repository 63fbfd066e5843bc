//! Errors of building an SPH solver (stepping errors are [`deform_core::solver::StepError`]).

use thiserror::Error;

/// Why an SPH solver or particle set could not be built.
#[derive(Debug, Error)]
pub enum SphError {
    /// A point file could not be read.
    #[error("cannot read point file {path}: {error}")]
    Io {
        /// Path as given.
        path: String,
        /// The I/O error.
        error: std::io::Error,
    },
    /// A point file has a malformed line.
    #[error("{path}:{line}: {problem}")]
    PointFile {
        /// Path as given.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong and what was expected.
        problem: String,
    },
    /// A parameter is out of its valid range.
    #[error("invalid `{name}`: {problem}")]
    Invalid {
        /// Parameter name.
        name: String,
        /// What is wrong and what was expected.
        problem: String,
    },
    /// A region selects no particle.
    #[error("region `{name}` selects no particle")]
    EmptyRegion {
        /// Region description.
        name: String,
    },
    /// A particle's neighbourhood cannot give a deformation gradient (fewer than three
    /// non-coplanar neighbours: the correction matrix is singular).
    #[error("particle {particle} at {position:?} has a degenerate neighbourhood ({neighbours} neighbours): the gradient correction is singular; increase the support radius")]
    DegenerateNeighbourhood {
        /// Particle index.
        particle: usize,
        /// Rest position, m.
        position: [f64; 3],
        /// Number of neighbours.
        neighbours: usize,
    },
    /// The sparse linear solver failed at set-up.
    #[error("sparse solver set-up failed: {0}")]
    Linear(String),
    /// The scene could not be turned into a solver.
    #[error("scene: {0}")]
    Scene(String),
    /// A value of the scene's `[sph]` table is invalid (at the value's place in the file).
    #[error("{location}: `sph.{key}` {problem}")]
    SceneValue {
        /// `file:line:column` of the value (of the `[sph]` table when the key is absent).
        location: deform_scene::Location,
        /// The key below `[sph]`, e.g. `hourglass` or `fixed.2` (1-based entry).
        key: String,
        /// What is wrong and what was expected.
        problem: String,
    },
    /// A material could not be created.
    #[error(transparent)]
    Material(#[from] deform_core::material::MaterialError),
}
