//! One file per subcommand.

pub mod bench;
pub mod check;
pub mod curves;
pub mod fit;
pub mod fit_scene;
pub mod materials;
pub mod render;
pub mod run;
pub mod validate;
