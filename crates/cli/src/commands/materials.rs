//! `deform materials [NAME]`: the model catalogue — every elastic model with its
//! parameters, units, defaults, energy and source, then the plastic models that any of
//! them can take through `--param plasticity=NAME` (or `plasticity = "NAME"` in a scene).
//! `NAME` may be an elastic model or a plastic one.

use deform_core::material::ParamSpec;
use deform_materials::plastic::PlasticInfo;

use crate::CliError;

/// Arguments of `deform materials`.
#[derive(clap::Args, Debug)]
pub struct MaterialsArgs {
    /// Describe only this model (an elastic model, or a plastic one such as von-mises).
    pub name: Option<String>,
}

fn print_param(p: &ParamSpec) {
    let default = p
        .default
        .map(|d| format!(", default {d}"))
        .unwrap_or_else(|| ", required".into());
    println!(
        "    {:<20} [{}] {} ({}{})",
        p.name,
        p.unit,
        p.doc,
        p.range_text(),
        default
    );
}

fn print_plastic(p: &PlasticInfo) {
    println!("  plasticity = \"{}\"", p.name);
    println!("    {}", p.summary);
    println!("    source: {}", p.source);
    for s in &p.params {
        print!("  ");
        print_param(s);
    }
}

/// Prints every model (or one) with its parameters, units, defaults, formula, source.
pub fn run(args: MaterialsArgs) -> Result<(), CliError> {
    let registry = deform_materials::registry();
    let plastic = deform_materials::plastic::infos();
    if let Some(n) = &args.name {
        if let Some(p) = plastic.iter().find(|p| p.name == n) {
            println!("plastic model (combine with any elastic model):");
            print_plastic(p);
            return Ok(());
        }
    }
    let infos: Vec<_> = match &args.name {
        Some(n) => vec![registry.get(n).map_err(CliError::input)?.info().clone()],
        None => registry.infos().cloned().collect(),
    };
    for info in infos {
        println!("{}  ({})", info.name, info.origin);
        println!("  {}", info.summary);
        println!("  Ψ = {}", info.energy);
        println!("  source: {}", info.source);
        println!("  parameters (either youngs_modulus + poisson_ratio, or mu + lambda):");
        for p in &info.params {
            print_param(p);
        }
        println!();
    }
    println!("Plasticity: add `plasticity = NAME` and its parameters to any model's table");
    println!("(--param plasticity=von-mises …). J ≤ 0 trial states never flow.");
    for p in &plastic {
        print_plastic(p);
    }
    Ok(())
}
