//! One file per subcommand.

pub mod curves;
pub mod materials;
