//! `deform`: the command-line front end. It parses arguments, calls the libraries, and
//! turns their errors into one clear line on stderr with exit code 2 (bad input) or 1
//! (a run that failed). It knows no physics.

mod commands;
mod error;

use clap::{Parser, Subcommand};

pub use error::CliError;

/// Simulate highly deformable objects (MPM and meshless SPH) and compare constitutive laws.
#[derive(Parser, Debug)]
#[command(name = "deform", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Homogeneous stress–stretch curves of one or more materials.
    Curves(commands::curves::CurvesArgs),
    /// List the material models, or describe one.
    Materials(commands::materials::MaterialsArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Curves(a) => commands::curves::run(a),
        Command::Materials(a) => commands::materials::run(a),
    };
    if let Err(e) = result {
        eprintln!("{}", e.report());
        std::process::exit(e.exit_code());
    }
}
