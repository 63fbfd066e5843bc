//! What can go wrong in a fit, one variant per cause. Every variant is bad input (the
//! CLI exits with code 2) except [`FitError::Io`] on output and [`FitError::Solver`].

use std::path::PathBuf;

use crate::data::Location;

/// A fit that cannot start or finish.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// A data file could not be read.
    #[error("{}: {why}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The operating system's reason.
        why: String,
    },
    /// A data file is malformed at a line (and column).
    #[error("{at}{}: {why}", column.map(|c| format!(":{c}")).unwrap_or_default())]
    Data {
        /// File and line.
        at: Location,
        /// 1-based column, when one field is at fault.
        column: Option<usize>,
        /// What is wrong.
        why: String,
    },
    /// A `--param`, `--fix` or `--weight` argument is malformed.
    #[error("`{arg}`: {why}")]
    Argument {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        why: String,
    },
    /// A parameter name the model does not have.
    #[error("`{arg}`: unknown parameter `{name}` of model `{model}` (its parameters: {accepted})")]
    UnknownParameter {
        /// The argument as given.
        arg: String,
        /// The name.
        name: String,
        /// The model.
        model: String,
        /// The numeric parameters it accepts.
        accepted: String,
    },
    /// The model refused its parameter table (missing or out-of-range values).
    #[error("model `{model}` with the start values: {why}")]
    Model {
        /// The model.
        model: String,
        /// The registry's message.
        why: String,
    },
    /// The law cannot evaluate a data point at the start values.
    #[error("{at}: model `{model}` cannot evaluate mode `{mode}` at stretch {stretch} with the start values: {why}")]
    Unevaluable {
        /// Where the point was read.
        at: Location,
        /// The model.
        model: String,
        /// The mode.
        mode: &'static str,
        /// The stretch.
        stretch: f64,
        /// Why (no lateral solution, non-finite stress).
        why: String,
    },
    /// The data do not determine a parameter (no effect, or dependent on others).
    #[error("the data do not determine `{param}`: {why}")]
    Undetermined {
        /// The parameter.
        param: String,
        /// Why.
        why: String,
    },
    /// The optimiser stopped without a result.
    #[error("the least-squares solver stopped: {0}")]
    Solver(String),
}

impl FitError {
    /// Whether the error is the user's input (exit code 2) rather than a failed run.
    pub fn is_input(&self) -> bool {
        !matches!(self, FitError::Solver(_))
    }
}
