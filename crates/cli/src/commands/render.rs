//! `deform render OUTDIR [--every N] [--view xy|xz|yz|iso] [--field NAME]`: PNG
//! pictures of the frames of a run and a contact sheet (`crate::render`).

use std::path::PathBuf;
use std::time::Instant;

use crate::render::{render, RenderError, RenderOptions, View};
use crate::CliError;

/// Arguments of `deform render`.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The output folder of a run (with frames.pvd).
    pub outdir: PathBuf,
    /// Draw every N-th frame (the last one always).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub every: usize,
    /// Camera: xy (x right, y up), xz (x right, z up), yz (y right, z up), iso.
    #[arg(long, value_enum, default_value_t = View::Iso)]
    pub view: View,
    /// The per-particle field to colour by (a point array of the frames: von_mises,
    /// J, velocity, plastic_strain, material_id, stress, F, id); vectors and tensors
    /// by their norm. Default: von_mises, else the first field there is.
    #[arg(long, value_name = "NAME")]
    pub field: Option<String>,
    /// Where the pictures go (default OUTDIR/render).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Picture width in pixels (the height is 3/4 of it).
    #[arg(long, value_name = "PX", default_value_t = 800)]
    pub width: usize,
}

/// Renders the run and prints where the pictures went.
pub fn run(args: RenderArgs) -> Result<(), CliError> {
    let start = Instant::now();
    let opts = RenderOptions {
        dir: args.outdir,
        out: args.out,
        every: args.every,
        view: args.view,
        field: args.field,
        width: args.width,
    };
    let r = render(&opts).map_err(|e| match e {
        RenderError::Write(_) => CliError::run(e),
        _ => CliError::input(e),
    })?;
    let scale = r.scale.map_or(String::new(), |(l, lo, hi)| {
        format!(", coloured by {l} from {lo:.4e} to {hi:.4e}")
    });
    println!(
        "{} frame pictures ({} view{scale}) and {} in {} in {:.2} s",
        r.images.len(),
        opts.view.name(),
        r.sheet
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into_owned()),
        r.out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
