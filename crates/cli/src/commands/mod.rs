//! One file per subcommand.

pub mod check;
pub mod curves;
pub mod materials;
pub mod run;
