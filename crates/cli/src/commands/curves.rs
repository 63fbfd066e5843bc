//! `deform curves`: homogeneous stress–stretch curves. (Being written: issue 2.)

use crate::CliError;

/// Arguments of `deform curves`.
#[derive(clap::Args, Debug)]
pub struct CurvesArgs {}

/// Not written yet.
pub fn run(_args: CurvesArgs) -> Result<(), CliError> {
    Err(CliError::input("`deform curves` is not implemented yet"))
}
