//! Whole-file atomic writes.

use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use super::OutputError;

/// Held while a file is being written: [`exit_between_writes`] takes it, so that the
/// process never ends with a temporary file or half a line on disk.
static WRITING: Mutex<()> = Mutex::new(());

/// Temporary names are unique within the process too (two writers of one path).
static SERIAL: AtomicU64 = AtomicU64::new(0);

/// Runs `f` while no other file write of this module is in progress.
pub(crate) fn between_writes<R>(f: impl FnOnce() -> R) -> R {
    let _guard = WRITING.lock().unwrap_or_else(|e| e.into_inner());
    f()
}

/// Ends the process with `code` once no write is in progress (an atomic write or a
/// series append), and lets none start: a second Ctrl-C leaves only whole files and
/// no temporary file behind.
pub fn exit_between_writes(code: i32) -> ! {
    let _guard = WRITING.lock().unwrap_or_else(|e| e.into_inner());
    std::process::exit(code)
}

/// Writes `bytes` to `path` atomically: to a temporary file in the same directory
/// (`.<name>.tmp-<pid>-<n>`, unique per process and call), then renamed over `path`,
/// so readers and an interrupted or killed run see the old file or the new one, never
/// a part, and two writers never share a temporary file. (No fsync: the guarantee is
/// against process crashes, not power loss.) On failure the temporary file is removed
/// and `path` is untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let name = path
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(
        ".{name}.tmp-{}-{}",
        std::process::id(),
        SERIAL.fetch_add(1, Ordering::Relaxed)
    ));
    let _guard = WRITING.lock().unwrap_or_else(|e| e.into_inner());
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        OutputError::io(path, e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_content_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("deform-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.txt")]);
        // A directory that does not exist: an error naming the path, nothing left behind.
        let bad = dir.join("missing").join("b.txt");
        let e = write_atomic(&bad, b"x").unwrap_err();
        assert!(e.to_string().contains("b.txt"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
