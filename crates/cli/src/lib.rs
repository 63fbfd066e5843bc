//! The library behind the `deform` binary: each subcommand's implementation
//! (`commands`), the step loop that writes a run's files (`driver`), and the error type
//! that carries the exit code. `main.rs` only parses arguments; other front ends (the
//! Python package in `python/`) call the same functions, so they print and write
//! exactly what the command line does. It knows no physics.

pub mod build;
pub mod commands;
pub mod driver;
mod error;
pub mod front_error;
pub mod progress;
pub mod render;
pub mod stability;
mod validate;

/// The MPM bench cube (`deform validate`, the bench and example `bench_cube`, the MPM
/// free-fall and no-allocation tests).
pub use validate::bench_cube;
/// The SPH validation studies (`deform validate`, the SPH examples and long tests).
pub use validate::sph_studies;

pub use error::CliError;
