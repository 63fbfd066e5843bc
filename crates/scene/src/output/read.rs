//! Reading back what the writers wrote: a `.pvd` index and `.vtu` files with inline
//! binary arrays (`header_type="UInt64"`, uncompressed — the format of
//! [`super::vtu_bytes`] and [`super::tools_vtu_bytes`]). Other VTK encodings
//! (ascii, appended, compressed) are refused with a message, not guessed at.

use std::path::{Path, PathBuf};

use thiserror::Error;

use super::base64::decode;

/// A file could not be read as a deform output file.
#[derive(Debug, Error)]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("cannot read {path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// The file's content is not what deform writes.
    #[error("{path}: {why}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What was wrong.
        why: String,
    },
}

/// One `DataArray`, values widened to f64.
#[derive(Clone, Debug, PartialEq)]
pub struct Array {
    /// `Name`.
    pub name: String,
    /// `NumberOfComponents`.
    pub components: usize,
    /// The values, tuple by tuple.
    pub values: Vec<f64>,
}

/// The content of one `.vtu` piece.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VtuData {
    /// Point positions, m.
    pub points: Vec<[f64; 3]>,
    /// Point data arrays in file order.
    pub point_data: Vec<Array>,
    /// Cell data arrays in file order.
    pub cell_data: Vec<Array>,
    /// Cell connectivity (point indices).
    pub connectivity: Vec<usize>,
    /// End offset of each cell in `connectivity`.
    pub offsets: Vec<usize>,
}

impl VtuData {
    /// The point array called `name`.
    pub fn point_array(&self, name: &str) -> Option<&Array> {
        self.point_data.iter().find(|a| a.name == name)
    }

    /// The cell array called `name`.
    pub fn cell_array(&self, name: &str) -> Option<&Array> {
        self.cell_data.iter().find(|a| a.name == name)
    }

    /// The cells that have three points (triangles).
    pub fn triangles(&self) -> impl Iterator<Item = (usize, [usize; 3])> + '_ {
        let mut start = 0;
        self.offsets
            .iter()
            .enumerate()
            .filter_map(move |(k, &end)| {
                let cell = self.connectivity.get(start..end);
                start = end;
                match cell {
                    Some(&[a, b, c]) => Some((k, [a, b, c])),
                    _ => None,
                }
            })
    }
}

fn format_error(path: &Path, why: impl Into<String>) -> ReadError {
    ReadError::Format {
        path: path.to_path_buf(),
        why: why.into(),
    }
}

fn read_text(path: &Path) -> Result<String, ReadError> {
    std::fs::read_to_string(path).map_err(|error| ReadError::Io {
        path: path.to_path_buf(),
        error,
    })
}

/// The value of attribute `name` in the tag text `tag`.
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let at = tag.find(&key)? + key.len();
    Some(&tag[at..at + tag[at..].find('"')?])
}

/// The entries of a `.pvd` collection: (time in s, file path resolved against the
/// index's folder), in file order.
pub fn read_pvd(path: &Path) -> Result<Vec<(f64, PathBuf)>, ReadError> {
    let text = read_text(path)?;
    if !text.contains("type=\"Collection\"") {
        return Err(format_error(path, "not a ParaView collection (.pvd) file"));
    }
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut out = Vec::new();
    for (line, chunk) in text.split("<DataSet").skip(1).enumerate() {
        let tag = &chunk[..chunk.find('>').unwrap_or(chunk.len())];
        let time = attribute(tag, "timestep").and_then(|t| t.parse::<f64>().ok());
        let file = attribute(tag, "file");
        match (time, file) {
            (Some(t), Some(f)) => out.push((t, dir.join(f))),
            _ => {
                return Err(format_error(
                    path,
                    format!(
                        "DataSet entry {} lacks a numeric timestep or a file",
                        line + 1
                    ),
                ))
            }
        }
    }
    Ok(out)
}

fn widen(path: &Path, ty: &str, bytes: &[u8]) -> Result<Vec<f64>, ReadError> {
    macro_rules! each {
        ($t:ty) => {
            bytes
                .chunks_exact(std::mem::size_of::<$t>())
                .map(|c| <$t>::from_le_bytes(c.try_into().unwrap()) as f64)
                .collect()
        };
    }
    Ok(match ty {
        "Float64" => each!(f64),
        "Float32" => each!(f32),
        "Int64" => each!(i64),
        "UInt64" => each!(u64),
        "Int32" => each!(i32),
        "UInt32" => each!(u32),
        "Int8" => each!(i8),
        "UInt8" => each!(u8),
        other => {
            return Err(format_error(
                path,
                format!("unsupported array type {other}"),
            ))
        }
    })
}

/// Decodes every `DataArray` of `section` (the text between `<Tag>` and `</Tag>`).
fn arrays(path: &Path, section: &str) -> Result<Vec<Array>, ReadError> {
    let mut out = Vec::new();
    for chunk in section.split("<DataArray").skip(1) {
        let close = chunk
            .find('>')
            .ok_or_else(|| format_error(path, "unterminated DataArray tag"))?;
        let tag = &chunk[..close];
        let name = attribute(tag, "Name").unwrap_or("").to_string();
        if attribute(tag, "format") != Some("binary") {
            return Err(format_error(
                path,
                format!("array `{name}` is not inline binary (deform writes format=\"binary\")"),
            ));
        }
        let ty = attribute(tag, "type").unwrap_or("");
        let components = attribute(tag, "NumberOfComponents")
            .map_or(Ok(1), str::parse::<usize>)
            .map_err(|_| format_error(path, format!("array `{name}`: bad NumberOfComponents")))?
            .max(1);
        let body_end = chunk
            .find("</DataArray>")
            .ok_or_else(|| format_error(path, format!("array `{name}` is not closed")))?;
        let raw = decode(&chunk[close + 1..body_end])
            .ok_or_else(|| format_error(path, format!("array `{name}`: bad base64")))?;
        if raw.len() < 8 {
            return Err(format_error(
                path,
                format!("array `{name}`: no size header"),
            ));
        }
        let len = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
        if len != raw.len() - 8 {
            return Err(format_error(
                path,
                format!(
                    "array `{name}`: header says {len} bytes, {} follow",
                    raw.len() - 8
                ),
            ));
        }
        out.push(Array {
            values: widen(path, ty, &raw[8..])?,
            name,
            components,
        });
    }
    Ok(out)
}

fn section<'a>(text: &'a str, tag: &str) -> &'a str {
    let open = format!("<{tag}>");
    let close = format!("</{tag}>");
    match (text.find(&open), text.find(&close)) {
        (Some(a), Some(b)) if b > a => &text[a + open.len()..b],
        _ => "",
    }
}

/// Reads a `.vtu` file written by deform.
pub fn read_vtu(path: &Path) -> Result<VtuData, ReadError> {
    let text = read_text(path)?;
    if !text.contains("type=\"UnstructuredGrid\"") {
        return Err(format_error(
            path,
            "not a VTK unstructured grid (.vtu) file",
        ));
    }
    if text.contains("compressor=") {
        return Err(format_error(path, "compressed arrays are not read"));
    }
    if !text.contains("header_type=\"UInt64\"") {
        return Err(format_error(path, "expected header_type=\"UInt64\""));
    }
    let points = arrays(path, section(&text, "Points"))?;
    let p = points
        .first()
        .filter(|a| a.components == 3)
        .ok_or_else(|| format_error(path, "no 3-component Points array"))?;
    let cells = arrays(path, section(&text, "Cells"))?;
    let index = |name: &str| -> Vec<usize> {
        cells
            .iter()
            .find(|a| a.name == name)
            .map_or(Vec::new(), |a| {
                a.values.iter().map(|&v| v as usize).collect()
            })
    };
    let data = VtuData {
        points: p
            .values
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
        point_data: arrays(path, section(&text, "PointData"))?,
        cell_data: arrays(path, section(&text, "CellData"))?,
        connectivity: index("connectivity"),
        offsets: index("offsets"),
    };
    let n = data.points.len();
    for a in &data.point_data {
        if a.values.len() != n * a.components {
            return Err(format_error(
                path,
                format!(
                    "point array `{}` has {} values for {n} points",
                    a.name,
                    a.values.len()
                ),
            ));
        }
    }
    if data.connectivity.iter().any(|&i| i >= n)
        || data.offsets.iter().any(|&o| o > data.connectivity.len())
    {
        return Err(format_error(
            path,
            "cell connectivity points past the points",
        ));
    }
    Ok(data)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::{tools_vtu_bytes, vtu_bytes, PvdIndex, ToolFrame};
    use crate::Field;
    use deform_core::solver::FrameData;

    #[test]
    fn frames_and_tools_round_trip() {
        let dir = std::env::temp_dir().join(format!("deform-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let frame = FrameData {
            position: vec![[0.1, 0.2, 0.3], [1.0, 2.0, 3.0]],
            velocity: vec![[0.0, -1.0, 0.0], [0.5, 0.0, 0.25]],
            jacobian: vec![1.0, 0.9],
            von_mises: vec![0.0, 12.5],
            plastic_strain: vec![0.0, 0.01],
            material_id: vec![0, 3],
            stress: vec![[1.0; 9], [-2.0; 9]],
            deformation_gradient: vec![[0.5; 9], [0.25; 9]],
            id: vec![1, 0],
        };
        std::fs::write(dir.join("f.vtu"), vtu_bytes(&frame, &Field::ALL)).unwrap();
        let d = read_vtu(&dir.join("f.vtu")).unwrap();
        assert_eq!(d.points, frame.position);
        assert_eq!(d.point_array("J").unwrap().values, vec![1.0, 0.9]);
        assert_eq!(d.point_array("velocity").unwrap().components, 3);
        assert_eq!(d.point_array("stress").unwrap().values[9], -2.0);
        assert_eq!(d.point_array("id").unwrap().values, vec![1.0, 0.0]);
        assert_eq!(d.point_array("material_id").unwrap().values, vec![0.0, 3.0]);

        let tools = ToolFrame {
            vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            triangles: vec![[0, 1, 2], [0, 1, 3]],
            tool: vec![0, 5],
        };
        std::fs::write(dir.join("t.vtu"), tools_vtu_bytes(&tools)).unwrap();
        let d = read_vtu(&dir.join("t.vtu")).unwrap();
        let tri: Vec<_> = d.triangles().collect();
        assert_eq!(tri, vec![(0, [0, 1, 2]), (1, [0, 1, 3])]);
        assert_eq!(d.cell_array("tool").unwrap().values, vec![0.0, 5.0]);

        let mut pvd = PvdIndex::default();
        pvd.push(0.0, "f.vtu".into());
        pvd.push(0.25, "t.vtu".into());
        pvd.write(&dir.join("x.pvd")).unwrap();
        let entries = read_pvd(&dir.join("x.pvd")).unwrap();
        assert_eq!(
            entries,
            vec![(0.0, dir.join("f.vtu")), (0.25, dir.join("t.vtu"))]
        );

        // Not deform's format: a clear message.
        std::fs::write(dir.join("bad.vtu"), "<VTKFile type=\"PolyData\">").unwrap();
        let e = read_vtu(&dir.join("bad.vtu")).unwrap_err().to_string();
        assert!(
            e.contains("bad.vtu") && e.contains("unstructured grid"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
