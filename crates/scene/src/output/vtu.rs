//! One output frame as a VTK XML unstructured grid (`.vtu`) of vertex cells.
//!
//! Arrays are inline binary: each is base64 of a little-endian `UInt64` byte count
//! followed by the raw little-endian values, encoded as one stream (VTK's
//! `header_type="UInt64"`, uncompressed), which ParaView and VTK read directly.

use std::fmt::Write;
use std::path::Path;

use super::base64::encode_into;
use super::{write_atomic, OutputError};
use crate::Field;
use deform_core::solver::FrameData;

/// Appends one inline binary `DataArray` element.
pub(super) fn data_array(s: &mut String, ty: &str, name: &str, components: usize, bytes: &[u8]) {
    let _ = write!(
        s,
        "        <DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"binary\">\n          "
    );
    let mut raw = Vec::with_capacity(8 + bytes.len());
    raw.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    raw.extend_from_slice(bytes);
    encode_into(&raw, s);
    s.push_str("\n        </DataArray>\n");
}

fn f64_bytes(values: impl Iterator<Item = f64>) -> Vec<u8> {
    values.flat_map(f64::to_le_bytes).collect()
}

/// The `.vtu` text of a frame: positions, then `fields` as point data.
pub fn vtu_bytes(frame: &FrameData, fields: &[Field]) -> String {
    let n = frame.position.len();
    let mut s = String::with_capacity(n * 120 + 1024);
    let _ = write!(
        s,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n      <PointData>\n"
    );
    for &f in fields {
        let name = f.name();
        match f {
            Field::Velocity if frame.velocity.len() == n => data_array(
                &mut s,
                "Float64",
                name,
                3,
                &f64_bytes(frame.velocity.iter().flatten().copied()),
            ),
            Field::J if frame.jacobian.len() == n => data_array(
                &mut s,
                "Float64",
                name,
                1,
                &f64_bytes(frame.jacobian.iter().copied()),
            ),
            Field::VonMises if frame.von_mises.len() == n => data_array(
                &mut s,
                "Float64",
                name,
                1,
                &f64_bytes(frame.von_mises.iter().copied()),
            ),
            Field::PlasticStrain if frame.plastic_strain.len() == n => data_array(
                &mut s,
                "Float64",
                name,
                1,
                &f64_bytes(frame.plastic_strain.iter().copied()),
            ),
            Field::MaterialId if frame.material_id.len() == n => {
                let b: Vec<u8> = frame
                    .material_id
                    .iter()
                    .flat_map(|&m| (m as i32).to_le_bytes())
                    .collect();
                data_array(&mut s, "Int32", name, 1, &b)
            }
            Field::Stress if frame.stress.len() == n => data_array(
                &mut s,
                "Float64",
                name,
                9,
                &f64_bytes(frame.stress.iter().flatten().copied()),
            ),
            Field::F if frame.deformation_gradient.len() == n => data_array(
                &mut s,
                "Float64",
                name,
                9,
                &f64_bytes(frame.deformation_gradient.iter().flatten().copied()),
            ),
            Field::Id if frame.id.len() == n => {
                let b: Vec<u8> = frame.id.iter().flat_map(|&i| i.to_le_bytes()).collect();
                data_array(&mut s, "UInt32", name, 1, &b)
            }
            // A solver that does not fill a column: leave the array out.
            _ => {}
        }
    }
    s.push_str("      </PointData>\n      <Points>\n");
    data_array(
        &mut s,
        "Float64",
        "position",
        3,
        &f64_bytes(frame.position.iter().flatten().copied()),
    );
    s.push_str("      </Points>\n      <Cells>\n");
    let conn: Vec<u8> = (0..n as i64).flat_map(i64::to_le_bytes).collect();
    data_array(&mut s, "Int64", "connectivity", 1, &conn);
    let offs: Vec<u8> = (1..=n as i64).flat_map(i64::to_le_bytes).collect();
    data_array(&mut s, "Int64", "offsets", 1, &offs);
    // VTK_VERTEX = 1.
    data_array(&mut s, "UInt8", "types", 1, &vec![1u8; n]);
    s.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    s
}

/// Writes a frame atomically.
pub fn write_vtu(path: &Path, frame: &FrameData, fields: &[Field]) -> Result<(), OutputError> {
    write_atomic(path, vtu_bytes(frame, fields).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::base64::decode;

    /// Decodes the array called `name` from `xml`: (type, components, bytes).
    pub(crate) fn array(xml: &str, name: &str) -> (String, usize, Vec<u8>) {
        let tag = format!("Name=\"{name}\"");
        let at = xml.find(&tag).unwrap_or_else(|| panic!("no array {name}"));
        let open = xml[..at].rfind("<DataArray").unwrap();
        let head_end = at + xml[at..].find('>').unwrap();
        let head = &xml[open..head_end];
        let attr = |a: &str| {
            let k = head.find(&format!("{a}=\"")).unwrap() + a.len() + 2;
            head[k..k + head[k..].find('"').unwrap()].to_string()
        };
        let body_end = head_end + xml[head_end..].find("</DataArray>").unwrap();
        let raw = decode(&xml[head_end + 1..body_end]).unwrap();
        let len = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
        assert_eq!(len, raw.len() - 8, "header byte count of {name}");
        (
            attr("type"),
            attr("NumberOfComponents").parse().unwrap(),
            raw[8..].to_vec(),
        )
    }

    #[test]
    fn arrays_round_trip() {
        let frame = FrameData {
            position: vec![[0.1, 0.2, 0.3], [1.0, 2.0, 3.0]],
            velocity: vec![[0.0, -1.0, 0.0], [0.5, 0.0, 0.25]],
            jacobian: vec![1.0, 0.9],
            von_mises: vec![0.0, 12.5],
            plastic_strain: vec![0.0, 0.01],
            material_id: vec![0, 3],
            stress: vec![[1.0; 9], [2.0; 9]],
            deformation_gradient: vec![[0.5; 9], [0.25; 9]],
            id: vec![7, 4],
        };
        let xml = vtu_bytes(&frame, &Field::ALL);
        assert!(xml.contains("NumberOfPoints=\"2\" NumberOfCells=\"2\""));
        let (ty, nc, b) = array(&xml, "position");
        assert_eq!((ty.as_str(), nc), ("Float64", 3));
        let v: Vec<f64> = b
            .chunks(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(v, vec![0.1, 0.2, 0.3, 1.0, 2.0, 3.0]);
        let (ty, _, b) = array(&xml, "material_id");
        assert_eq!(ty, "Int32");
        assert_eq!(b, [0, 0, 0, 0, 3, 0, 0, 0]);
        let (_, _, b) = array(&xml, "von_mises");
        assert_eq!(f64::from_le_bytes(b[8..16].try_into().unwrap()), 12.5);
        let (_, _, b) = array(&xml, "offsets");
        assert_eq!(i64::from_le_bytes(b[8..16].try_into().unwrap()), 2);
        let (ty, nc, b) = array(&xml, "stress");
        assert_eq!((ty.as_str(), nc, b.len()), ("Float64", 9, 18 * 8));
        assert_eq!(
            f64::from_le_bytes(b[9 * 8..10 * 8].try_into().unwrap()),
            2.0
        );
        let (ty, nc, _) = array(&xml, "F");
        assert_eq!((ty.as_str(), nc), ("Float64", 9));
        let (ty, _, b) = array(&xml, "id");
        assert_eq!(ty, "UInt32");
        assert_eq!(b, [7, 0, 0, 0, 4, 0, 0, 0]);
        // Only the requested fields.
        let xml = vtu_bytes(&frame, &[Field::J]);
        assert!(xml.contains("Name=\"J\"") && !xml.contains("Name=\"velocity\""));
    }
}
