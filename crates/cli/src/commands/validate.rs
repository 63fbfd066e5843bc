//! `deform validate [--quick] [--out DIR]`: the analytic validation cases
//! (`docs/validation.md`), a table on stdout, `validation.md`, `validation.json` and
//! SVG plots in DIR; exit code 1 if a case fails.

use std::path::PathBuf;
use std::time::Instant;

use crate::validate::{report, run_all};
use crate::CliError;

/// Arguments of `deform validate`.
#[derive(clap::Args, Debug)]
pub struct ValidateArgs {
    /// Run only the subset CI affords (a few minutes in release).
    #[arg(long)]
    pub quick: bool,
    /// Output folder for validation.md, validation.json and the plots.
    #[arg(long, default_value = "validation")]
    pub out: PathBuf,
}

/// Runs every case, prints the table, writes the files.
pub fn run(args: ValidateArgs) -> Result<(), CliError> {
    let t0 = Instant::now();
    let mut progress = |what: &str| eprintln!("[{:7.1} s] {what}", t0.elapsed().as_secs_f64());
    let r = run_all(args.quick, &mut progress);
    let total = t0.elapsed().as_secs_f64();
    println!("{}", report::table(&r));
    for n in &r.notes {
        println!("note: {n}");
    }
    let command = format!(
        "deform validate{} --out {}",
        if args.quick { " --quick" } else { "" },
        args.out.display()
    );
    report::write(&r, &args.out, &command, total).map_err(CliError::run)?;
    let failed: Vec<String> = r
        .results
        .iter()
        .filter(|c| !c.pass)
        .map(|c| format!("{} {} {} ({})", c.case, c.variant, c.resolution, c.measure))
        .collect();
    println!(
        "{}/{} rows pass, {total:.1} s; wrote {}",
        r.results.len() - failed.len(),
        r.results.len(),
        args.out.join("validation.md").display()
    );
    if failed.is_empty() {
        Ok(())
    } else {
        Err(CliError::run(format!(
            "{} validation row(s) failed: {}",
            failed.len(),
            failed.join("; ")
        )))
    }
}
