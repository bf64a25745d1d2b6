//! Atomic file output: every file geokeep writes goes to a temporary name in its own directory
//! and is renamed into place, so a failed or interrupted write leaves no partial file.
//!
//! [`write`] is the one way the project writes a file: the run outputs, the reports and their
//! figures, the grid's manifest and table, and every file the command line writes.

use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

/// What marks a temporary name: `.<name>.tmp-<host>-<pid>-<counter>`.
const TEMP_MARK: &str = ".tmp-";

/// Whether a file name is one of [`write_with`]'s temporary names (left by an interrupted
/// write).
pub fn is_temporary_name(name: &str) -> bool {
    name.starts_with('.') && name.contains(TEMP_MARK)
}

/// This machine's host name, reduced to characters safe in a file name (`host` when it cannot
/// be read).
fn host_name() -> &'static str {
    static NAME: OnceLock<String> = OnceLock::new();
    NAME.get_or_init(|| {
        let raw = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .ok()
            .or_else(|| std::env::var("HOSTNAME").ok())
            .or_else(|| std::env::var("COMPUTERNAME").ok())
            .unwrap_or_default();
        let safe: String = raw
            .trim()
            .chars()
            .filter(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_'))
            .collect();
        if safe.is_empty() {
            "host".into()
        } else {
            safe
        }
    })
}

/// A file could not be written (or its directory created): the project's one file error.
pub type WriteError = geokeep_model::error::FileError;

/// Writes `path` through `body` into a temporary file beside it, syncs it and renames it into
/// place, creating its directory first; on any error the temporary file is removed and `path`
/// is untouched. The temporary name carries the host name, the process id and a counter, so
/// parallel writers never collide, even processes on different machines that share a file
/// system (and may have equal process ids), such as the shards of a grid.
pub fn write(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), WriteError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).map_err(|source| WriteError {
        path: dir.to_path_buf(),
        source,
    })?;
    if path.file_name().is_none() {
        return Err(WriteError {
            path: path.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file path"),
        });
    }
    write_with(path, body).map_err(|source| WriteError {
        path: path.to_path_buf(),
        source,
    })
}

/// [`write`] of a byte string.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    write(path, |w| w.write_all(bytes))
}

fn write_with(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(
        ".{name}{TEMP_MARK}{}-{}-{}",
        host_name(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let mut w = BufWriter::new(std::fs::File::create(&tmp)?);
        body(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_carry_the_host_and_are_recognised() {
        let dir = std::env::temp_dir().join(format!("geokeep-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.txt");
        let seen = std::cell::RefCell::new(Vec::new());
        write(&path, |_| {
            for e in std::fs::read_dir(&dir)? {
                seen.borrow_mut()
                    .push(e?.file_name().to_string_lossy().into_owned());
            }
            Ok(())
        })
        .unwrap();
        let seen = seen.into_inner();
        assert_eq!(seen.len(), 1, "{seen:?}");
        assert!(is_temporary_name(&seen[0]), "{}", seen[0]);
        assert!(seen[0].contains(host_name()), "{}", seen[0]);
        assert!(!is_temporary_name("x.txt") && !is_temporary_name(".hidden"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_body_leaves_neither_the_file_nor_a_temporary_and_names_the_path() {
        let dir = std::env::temp_dir().join(format!("geokeep-atomic-fail-{}", std::process::id()));
        let path = dir.join("sub").join("y.txt");
        let err = write(&path, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("body failed"))
        })
        .unwrap_err();
        assert_eq!(err.path, path);
        assert!(err.to_string().contains("y.txt") && err.to_string().contains("body failed"));
        assert!(!path.exists());
        assert_eq!(std::fs::read_dir(dir.join("sub")).unwrap().count(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
