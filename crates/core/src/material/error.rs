use thiserror::Error;

/// Why a material could not be created or evaluated.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MaterialError {
    /// No model of that name is registered (built in or plugin).
    #[error("unknown material model `{name}` (known: {known})")]
    UnknownModel {
        /// The name asked for.
        name: String,
        /// Comma-separated list of registered names.
        known: String,
    },
    /// A parameter the model does not take.
    #[error("unknown parameter `{param}` for model `{model}` (accepted: {accepted})")]
    UnknownParameter {
        /// Model name.
        model: String,
        /// The offending parameter name.
        param: String,
        /// Comma-separated list of accepted parameters.
        accepted: String,
    },
    /// A required parameter is missing.
    #[error("model `{model}` needs parameter {what}")]
    MissingParameter {
        /// Model name.
        model: String,
        /// What is missing, e.g. "`youngs_modulus` and `poisson_ratio`, or `mu` and `lambda`".
        what: String,
    },
    /// A parameter value is outside its allowed range.
    #[error("parameter `{param}` = {value} is out of range: expected {allowed}")]
    OutOfRange {
        /// Parameter name.
        param: String,
        /// The value given.
        value: f64,
        /// Human-readable range, e.g. "-1 < poisson_ratio < 0.5".
        allowed: String,
    },
    /// A parameter has the wrong kind of value (text where a number is expected…).
    #[error("parameter `{param}`: expected {expected}")]
    WrongType {
        /// Parameter name.
        param: String,
        /// What was expected.
        expected: String,
    },
    /// Parameters that cannot be given together.
    #[error("conflicting parameters for model `{model}`: {why}")]
    Conflict {
        /// Model name.
        model: String,
        /// Explanation.
        why: String,
    },
    /// A failure reported by a plugin (load, ABI, evaluation).
    #[error("plugin {plugin}: {why}")]
    Plugin {
        /// Plugin file or name.
        plugin: String,
        /// What went wrong.
        why: String,
    },
}
