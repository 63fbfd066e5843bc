//! A run's output folder as pictures need it: the frames listed in `frames.pvd`
//! (positions and one field), the tools' triangles of `tools.pvd` when present.

use std::path::{Path, PathBuf};

use deform_scene::output::read::{read_pvd, read_vtu, Array, ReadError};

use super::RenderError;

/// The index files of a run folder.
pub struct RunFolder {
    /// (time s, frame file) in order.
    pub frames: Vec<(f64, PathBuf)>,
    /// (time s, tools file), one per frame, if the run wrote tools.
    pub tools: Vec<(f64, PathBuf)>,
}

/// One frame, reduced to what is drawn.
pub struct Frame {
    /// Simulated time, s.
    pub time: f64,
    /// Particle positions, m.
    pub positions: Vec<[f64; 3]>,
    /// The field's value at each particle (empty when no field is drawn).
    pub values: Vec<f64>,
    /// The tools' triangles, world coordinates, m.
    pub tools: Vec<[[f64; 3]; 3]>,
}

impl RunFolder {
    /// Opens `dir`: it must hold a `frames.pvd` with at least one entry.
    pub fn open(dir: &Path) -> Result<Self, RenderError> {
        if !dir.is_dir() {
            return Err(RenderError::NoFolder(dir.to_path_buf()));
        }
        let index = dir.join("frames.pvd");
        if !index.is_file() {
            return Err(RenderError::NoFrames(dir.to_path_buf()));
        }
        let frames = read_pvd(&index)?;
        if frames.is_empty() {
            return Err(RenderError::NoFrames(dir.to_path_buf()));
        }
        let tools_index = dir.join("tools.pvd");
        let tools = if tools_index.is_file() {
            read_pvd(&tools_index)?
        } else {
            Vec::new()
        };
        Ok(Self { frames, tools })
    }

    /// The point arrays of the first frame: (name, components).
    pub fn fields(&self) -> Result<Vec<(String, usize)>, RenderError> {
        let d = read_vtu(&self.frames[0].1)?;
        Ok(d.point_data
            .into_iter()
            .map(|a| (a.name, a.components))
            .collect())
    }

    /// Frame `k` with the values of `field` (if any).
    pub fn load(&self, k: usize, field: Option<&str>) -> Result<Frame, RenderError> {
        let (time, path) = &self.frames[k];
        let d = read_vtu(path)?;
        let values = match field {
            None => Vec::new(),
            Some(name) => {
                let a = d.point_array(name).ok_or_else(|| {
                    RenderError::Read(ReadError::Format {
                        path: path.clone(),
                        why: format!("no point array `{name}` (the first frame had one)"),
                    })
                })?;
                scalar(a)
            }
        };
        let tools = match self.tools.get(k) {
            None => Vec::new(),
            Some((_, p)) => {
                let t = read_vtu(p)?;
                t.triangles()
                    .map(|(_, [a, b, c])| [t.points[a], t.points[b], t.points[c]])
                    .collect()
            }
        };
        Ok(Frame {
            time: *time,
            positions: d.points,
            values,
            tools,
        })
    }
}

/// One number per point: the value of a scalar array, the Euclidean norm of a vector
/// (speed for `velocity`), the Frobenius norm of a tensor (`stress`, `F`).
pub fn scalar(a: &Array) -> Vec<f64> {
    if a.components == 1 {
        return a.values.clone();
    }
    a.values
        .chunks_exact(a.components)
        .map(|c| c.iter().map(|x| x * x).sum::<f64>().sqrt())
        .collect()
}

/// How a field's number is named on the colour bar.
pub fn scalar_label(name: &str, components: usize) -> String {
    match components {
        1 => name.to_string(),
        _ => format!("|{name}|"),
    }
}
