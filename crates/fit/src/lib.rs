//! # deform-fit
//!
//! Material identification from homogeneous tests: least-squares fits of any registered
//! law (built-in or plugin) to uniaxial, equibiaxial and pure-shear (planar) nominal
//! stress–stretch data, the engine of `deform fit --model` (`docs/fitting.md`).
//!
//! * [`data`]: the CSV files (`mode,stretch,nominal_stress`), errors located by file,
//!   line and column;
//! * [`param`]: `NAME=START[:MIN:MAX]`, `--fix`, and the bounded change of variables;
//! * [`problem`]: residuals (absolute or relative, per-mode weights) and the Jacobian
//!   (analytic from the law's sensitivities, else finite differences);
//! * [`fit`]: the identifiability check, Levenberg–Marquardt, standard errors, errors;
//! * [`stability`]: the Drucker check along each mode;
//! * [`simulator`]: fits through the simulator (`deform fit --scene`): the target
//!   series, its interpolation and residual, and Nelder–Mead over bounded parameters.

// `!(x > 0)` is deliberate: NaN input must take the "invalid" branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod data;
mod error;
pub mod fit;
pub mod param;
pub mod problem;
pub mod simulator;
pub mod stability;

pub use error::FitError;
pub use fit::{run, FitReport, ModeError};
pub use problem::{Problem, Residual};
