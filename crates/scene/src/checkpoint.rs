//! The checkpoint file header, one implementation for every writer and reader of
//! checkpoint files: `deform run --checkpoint-every` / `--resume` (MPM and SPH, in the
//! CLI's driver) and `deform_sim::Simulation::save_checkpoint` / `restore` (MPM, the
//! stepping API and the Python package), which read each other's files.
//!
//! Layout (little-endian): magic `DFMSIMCK`, format version (u32, [`VERSION`]), the length
//! of the scene's physics hash (u32) and the hash itself (`Scene::physics_hash`, UTF-8),
//! then the solver's state blob (`deform_core::solver::Solver::save_state`: the MPM blob
//! of `deform_mpm::checkpoint`, the SPH blob of `deform_sph::checkpoint`, each with its
//! own magic, version and digest). Version 1 held the hash of the scene text instead.
//!
//! [`fnv1a`] is the digest those state blobs end with.

/// First bytes of a checkpoint file.
pub const MAGIC: [u8; 8] = *b"DFMSIMCK";
/// Format version of the header written and read by this build (2: the header holds the
/// scene's physics hash, so edits that change no physics keep checkpoints valid).
pub const VERSION: u32 = 2;

/// Why a checkpoint file's header could not be read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum HeaderError {
    /// Shorter than a header, or not starting with [`MAGIC`].
    NotACheckpoint,
    /// Written in another format version (the one found).
    Version(u32),
    /// The scene hash runs past the end of the data.
    Truncated,
}

/// A checkpoint file split into its header and the solver's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Checkpoint<'a> {
    /// The physics hash of the scene the checkpoint was written for, as stored.
    pub scene_hash: &'a [u8],
    /// The solver's state blob (`Solver::restore_state` reads it).
    pub state: &'a [u8],
}

/// Appends the header for a scene of physics hash `scene_hash` to `out`; the caller
/// appends the solver's state after it.
pub fn write_header(out: &mut Vec<u8>, scene_hash: &str) {
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(scene_hash.len() as u32).to_le_bytes());
    out.extend_from_slice(scene_hash.as_bytes());
}

/// Splits a checkpoint file written after [`write_header`] into the scene hash and the
/// state; checks the magic and the version, not the hash (the caller compares it with
/// its scene's and says what differs).
pub fn read_header(bytes: &[u8]) -> Result<Checkpoint<'_>, HeaderError> {
    if bytes.len() < 16 || bytes[..8] != MAGIC {
        return Err(HeaderError::NotACheckpoint);
    }
    let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    if version != VERSION {
        return Err(HeaderError::Version(version));
    }
    let n = u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]) as usize;
    let scene_hash = bytes.get(16..16 + n).ok_or(HeaderError::Truncated)?;
    Ok(Checkpoint {
        scene_hash,
        state: &bytes[16 + n..],
    })
}

/// FNV-1a, 64 bit: the digest at the end of the solvers' state blobs.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_round_trip_and_errors() {
        let mut out = Vec::new();
        write_header(&mut out, "abc123");
        out.extend_from_slice(b"STATE");
        // The layout of the files written before this module: magic, version 2, the
        // hash's length and bytes, then the state.
        let mut expected = b"DFMSIMCK".to_vec();
        expected.extend_from_slice(&2u32.to_le_bytes());
        expected.extend_from_slice(&6u32.to_le_bytes());
        expected.extend_from_slice(b"abc123STATE");
        assert_eq!(out, expected);
        let c = read_header(&out).unwrap();
        assert_eq!((c.scene_hash, c.state), (&b"abc123"[..], &b"STATE"[..]));

        assert_eq!(read_header(b"DFMSIMCK"), Err(HeaderError::NotACheckpoint));
        let mut wrong = out.clone();
        wrong[0] = b'X';
        assert_eq!(read_header(&wrong), Err(HeaderError::NotACheckpoint));
        let mut v1 = out.clone();
        v1[8] = 1;
        assert_eq!(read_header(&v1), Err(HeaderError::Version(1)));
        let mut long = out[..16].to_vec();
        long[12] = 200;
        assert_eq!(read_header(&long), Err(HeaderError::Truncated));
    }

    #[test]
    fn fnv1a_matches_the_reference_values() {
        // Test vectors of the FNV-1a 64 reference (the empty string, "a", "foobar").
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }
}
