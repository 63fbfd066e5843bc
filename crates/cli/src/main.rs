//! `deform`: the command-line front end. It parses arguments, calls the libraries, and
//! turns their errors into one clear line on stderr with exit code 2 (bad input) or 1
//! (a run that failed). It knows no physics; the subcommands live in the library
//! (`lib.rs`), which the Python package calls too.

use clap::{Parser, Subcommand};
use deform_cli::commands;

/// Simulate highly deformable objects (MPM and meshless SPH) and compare constitutive laws.
#[derive(Parser, Debug)]
#[command(name = "deform", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Simulate a scene (without SCENE: the built-in jelly drop) and write ParaView
    /// frames, series.csv and summary.json.
    Run(commands::run::RunArgs),
    /// Validate a scene and print particle count, grid, wave speed, stable dt, memory.
    Check(commands::check::CheckArgs),
    /// Homogeneous stress–stretch curves of one or more materials.
    Curves(commands::curves::CurvesArgs),
    /// Fit a material law's parameters to homogeneous test data.
    Fit(commands::fit::FitArgs),
    /// List the material models, or describe one.
    Materials(commands::materials::MaterialsArgs),
    /// Run the analytic validation cases; table, validation.md/.json and plots.
    Validate(commands::validate::ValidateArgs),
    /// PNG pictures of a run's frames (particles, tools, colour bar) and a contact sheet.
    Render(commands::render::RenderArgs),
    /// Error against run time (bar wave sweep, Pareto front), scaling, peak memory.
    Bench(commands::bench::BenchArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(a) => commands::run::run(a),
        Command::Check(a) => commands::check::run(a),
        Command::Curves(a) => commands::curves::run(a),
        Command::Fit(a) => commands::fit::run(a),
        Command::Materials(a) => commands::materials::run(a),
        Command::Validate(a) => commands::validate::run(a),
        Command::Bench(a) => commands::bench::run(a),
        Command::Render(a) => commands::render::run(a),
    };
    if let Err(e) = result {
        eprintln!("{}", e.report());
        std::process::exit(e.exit_code());
    }
}
