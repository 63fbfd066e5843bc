//! Pictures of a run (`deform render`): PNG images of the frames a run wrote, and a
//! contact sheet, drawn in pure Rust (no system fonts or libraries).
//!
//! ```text
//! open OUTDIR: frames.pvd (+ tools.pvd)      — frames.rs
//! choose the field (default von_mises, J, … whichever the frames have)
//! load every N-th frame and the last: positions, the field, the tools' triangles
//! one layout for all: camera box, particle size, colour range   — picture.rs
//! each frame → shaded spheres, tools blended in front, colour bar → frame_NNNNN.png
//! up to 16 frames as thumbnails → contact_sheet.png            — sheet.rs
//! ```
//!
//! The pictures are orthographic ([`View`]); every particle is a sphere of 0.6 times
//! the particle spacing of the first frame, depth-tested, so the nearest surface shows.

pub mod canvas;
pub mod colormap;
pub mod frames;
pub mod picture;
pub mod sheet;
pub mod view;

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use thiserror::Error;

use deform_scene::output::read::ReadError;

pub use view::View;

use frames::{scalar_label, Frame, RunFolder};
use picture::{draw, short, Layout};

/// Why a run could not be rendered.
#[derive(Debug, Error)]
pub enum RenderError {
    /// The folder does not exist.
    #[error("{0}: no such folder (give the output folder of `deform run`)")]
    NoFolder(PathBuf),
    /// The folder has no frames.
    #[error(
        "{0}: no frames.pvd with frames in this folder (is it the output folder of `deform run`?)"
    )]
    NoFrames(PathBuf),
    /// `--field` names an array the frames do not have.
    #[error("unknown field `{field}`: the frames have {available}")]
    UnknownField {
        /// As given.
        field: String,
        /// The arrays there are.
        available: String,
    },
    /// `--every 0` or a width too small for a picture.
    #[error("{0}")]
    BadOption(String),
    /// A frame or index file could not be read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// A picture could not be written.
    #[error("cannot write {0}")]
    Write(String),
}

/// What to render.
pub struct RenderOptions {
    /// The run's output folder.
    pub dir: PathBuf,
    /// Where the pictures go (default `<dir>/render`).
    pub out: Option<PathBuf>,
    /// Every this many frames (the last frame is always drawn).
    pub every: usize,
    /// Camera direction.
    pub view: View,
    /// The point array to colour by (default: the first of von_mises, J, velocity,
    /// plastic_strain, material_id, … the frames have).
    pub field: Option<String>,
    /// Picture width, px (height 3/4 of it).
    pub width: usize,
}

/// What was rendered.
pub struct Rendered {
    /// The folder of the pictures.
    pub out: PathBuf,
    /// The frame pictures, in order.
    pub images: Vec<PathBuf>,
    /// The contact sheet.
    pub sheet: PathBuf,
    /// The field and its colour range, if one was drawn.
    pub scale: Option<(String, f64, f64)>,
}

/// The fields tried, in order, when `--field` is not given.
const PREFERRED: [&str; 5] = [
    "von_mises",
    "J",
    "velocity",
    "plastic_strain",
    "material_id",
];

/// Renders the run in `opts.dir`.
pub fn render(opts: &RenderOptions) -> Result<Rendered, RenderError> {
    if opts.every == 0 {
        return Err(RenderError::BadOption("--every must be at least 1".into()));
    }
    if opts.width < 160 {
        return Err(RenderError::BadOption(format!(
            "--width must be at least 160 px, got {}",
            opts.width
        )));
    }
    let run = RunFolder::open(&opts.dir)?;
    let fields = run.fields()?;
    let field = match &opts.field {
        Some(f) => {
            if !fields.iter().any(|(n, _)| n == f) {
                return Err(RenderError::UnknownField {
                    field: f.clone(),
                    available: if fields.is_empty() {
                        "no field but the positions".into()
                    } else {
                        fields
                            .iter()
                            .map(|(n, _)| format!("`{n}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    },
                });
            }
            Some(f.clone())
        }
        None => PREFERRED
            .iter()
            .find(|p| fields.iter().any(|(n, _)| n == *p))
            .map(|p| p.to_string())
            .or_else(|| fields.first().map(|(n, _)| n.clone())),
    };
    let label = field.as_ref().map(|f| {
        let c = fields.iter().find(|(n, _)| n == f).map_or(1, |x| x.1);
        scalar_label(f, c)
    });

    let n = run.frames.len();
    let mut chosen: Vec<usize> = (0..n).step_by(opts.every).collect();
    if chosen.last() != Some(&(n - 1)) {
        chosen.push(n - 1);
    }
    let frames: Vec<Frame> = chosen
        .par_iter()
        .map(|&k| run.load(k, field.as_deref()))
        .collect::<Result<_, _>>()?;
    let layout = Layout::fit(opts.view, &frames, label);

    let out = opts.out.clone().unwrap_or_else(|| opts.dir.join("render"));
    std::fs::create_dir_all(&out)
        .map_err(|e| RenderError::Write(format!("{}: {e}", out.display())))?;
    remove_stale(&out)?;
    let name = run_name(&opts.dir);
    let (w, h) = (opts.width, opts.width * 3 / 4);
    let images: Vec<PathBuf> = chosen
        .par_iter()
        .zip(&frames)
        .map(|(&k, f)| {
            let title = format!("{name}  t = {} s  frame {k}", short(f.time));
            let path = out.join(format!("frame_{k:05}.png"));
            draw(f, &layout, w, h, &title, true)
                .write_png(&path)
                .map_err(RenderError::Write)?;
            Ok(path)
        })
        .collect::<Result<_, RenderError>>()?;
    let picked: Vec<&Frame> = sheet::pick(frames.len())
        .into_iter()
        .map(|i| &frames[i])
        .collect();
    let sheet_path = out.join("contact_sheet.png");
    sheet::contact_sheet(&picked, &layout, &name)
        .write_png(&sheet_path)
        .map_err(RenderError::Write)?;
    Ok(Rendered {
        out,
        images,
        sheet: sheet_path,
        scale: layout
            .scale
            .as_ref()
            .map(|(r, l)| (l.clone(), r.min, r.max)),
    })
}

/// The folder's name (for titles).
fn run_name(dir: &Path) -> String {
    dir.canonicalize()
        .ok()
        .and_then(|d| d.file_name().map(|s| s.to_string_lossy().into_owned()))
        .unwrap_or_else(|| dir.display().to_string())
}

/// Removes the pictures of an earlier render in `out`, so the folder holds this one's.
fn remove_stale(out: &Path) -> Result<(), RenderError> {
    if let Ok(entries) = std::fs::read_dir(out) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if (name.starts_with("frame_") && name.ends_with(".png")) || name == "contact_sheet.png"
            {
                std::fs::remove_file(e.path())
                    .map_err(|err| RenderError::Write(format!("{}: {err}", e.path().display())))?;
            }
        }
    }
    Ok(())
}
