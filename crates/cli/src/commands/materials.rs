//! `deform materials [NAME]`: the model catalogue.

use crate::CliError;

/// Arguments of `deform materials`.
#[derive(clap::Args, Debug)]
pub struct MaterialsArgs {
    /// Describe only this model.
    pub name: Option<String>,
}

/// Prints every model (or one) with its parameters, units, defaults, formula, source.
pub fn run(args: MaterialsArgs) -> Result<(), CliError> {
    let registry = deform_materials::registry();
    let infos: Vec<_> = match &args.name {
        Some(n) => vec![registry.get(n).map_err(CliError::input)?.info().clone()],
        None => registry.infos().cloned().collect(),
    };
    for info in infos {
        println!("{}  ({})", info.name, info.origin);
        println!("  {}", info.summary);
        println!("  Ψ = {}", info.energy);
        println!("  source: {}", info.source);
        for p in &info.params {
            let default = p
                .default
                .map(|d| format!(", default {d}"))
                .unwrap_or_default();
            println!(
                "    {:<16} [{}] {} ({}{})",
                p.name,
                p.unit,
                p.doc,
                p.range_text(),
                default
            );
        }
        println!();
    }
    Ok(())
}
