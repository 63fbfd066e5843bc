//! Errors of scene loading, each with the file:line:column it points at.

use std::fmt;

use thiserror::Error;

use deform_core::collider::MeshError;
use deform_core::material::MaterialError;

/// A place in a scene file: `file:line:column`, both 1-based, column in characters.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// File name as the user gave it (or `<built-in>` for embedded scenes).
    pub file: String,
    /// Line, 1-based.
    pub line: usize,
    /// Column, 1-based, counted in characters.
    pub column: usize,
}

impl Location {
    /// The location of byte `offset` in `text`.
    pub fn from_offset(file: &str, text: &str, offset: usize) -> Self {
        let offset = offset.min(text.len());
        let mut start = offset;
        while !text.is_char_boundary(start) {
            start -= 1;
        }
        let before = &text[..start];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = before[line_start..].chars().count() + 1;
        Self {
            file: file.to_string(),
            line,
            column,
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// Why a scene could not be loaded. Every variant but [`SceneError::Io`] carries the
/// location of the offending key or value and says what was expected.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read {path}: {error}")]
    Io {
        /// Path as given.
        path: String,
        /// The I/O error.
        error: std::io::Error,
    },
    /// TOML syntax, an unknown key, a value of the wrong type or a missing key (the
    /// message comes from the TOML reader and names the expected form).
    #[error("{location}: {message}")]
    Syntax {
        /// Where.
        location: Location,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A value of the right type that is physically or logically invalid.
    #[error("{location}: `{key}` {problem}; expected {expected}")]
    Invalid {
        /// Where.
        location: Location,
        /// The key, e.g. `mpm.dx`.
        key: String,
        /// What is wrong with the value.
        problem: String,
        /// The accepted form or range.
        expected: String,
    },
    /// A body names a material the scene does not define.
    #[error("{location}: unknown material `{name}`; expected one of the scene's [[material]] names: {known}")]
    UnknownMaterial {
        /// Where.
        location: Location,
        /// The name used.
        name: String,
        /// The names defined, comma separated.
        known: String,
    },
    /// Two materials, colliders or probes share a name.
    #[error("{location}: duplicate {kind} name `{name}` (first at line {first_line}); expected unique names")]
    Duplicate {
        /// Where (the second use).
        location: Location,
        /// "material", "collider or probe".
        kind: String,
        /// The name.
        name: String,
        /// Line of the first definition.
        first_line: usize,
    },
    /// A body does not fit in the simulation domain.
    #[error("{location}: body {index} extends outside the domain: {detail}; expected it inside [mpm] domain_min..domain_max")]
    OutsideDomain {
        /// Where (the body's shape).
        location: Location,
        /// Body index in the file, 1-based.
        index: usize,
        /// Which axis and by how much.
        detail: String,
    },
    /// A mesh collider's file could not be read or is not a usable mesh (missing
    /// file, unknown format, a malformed line — the mesh error names the mesh file and
    /// its line —, no triangles, a non-finite vertex).
    #[error("{location}: collider `{collider}`: {error}")]
    Mesh {
        /// Where (the collider's `file` value).
        location: Location,
        /// The collider's name.
        collider: String,
        /// The mesh reader's error.
        error: Box<MeshError>,
    },
    /// The material registry rejected a material's model or parameters.
    #[error("{location}: material `{material}`: {error}")]
    Material {
        /// Where (the offending parameter, or the model key).
        location: Location,
        /// The scene's material name.
        material: String,
        /// The registry's error.
        error: Box<MaterialError>,
    },
}

impl SceneError {
    /// The location the error points at, if any.
    pub fn location(&self) -> Option<&Location> {
        match self {
            SceneError::Io { .. } => None,
            SceneError::Syntax { location, .. }
            | SceneError::Invalid { location, .. }
            | SceneError::UnknownMaterial { location, .. }
            | SceneError::Duplicate { location, .. }
            | SceneError::OutsideDomain { location, .. }
            | SceneError::Mesh { location, .. }
            | SceneError::Material { location, .. } => Some(location),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_become_line_and_column() {
        let text = "a = 1\nbé = 2\n";
        assert_eq!(Location::from_offset("f", text, 0).to_string(), "f:1:1");
        assert_eq!(Location::from_offset("f", text, 6).to_string(), "f:2:1");
        // 'é' is two bytes but one column.
        let eq = text.find("= 2").unwrap();
        assert_eq!(Location::from_offset("f", text, eq).to_string(), "f:2:4");
    }
}
