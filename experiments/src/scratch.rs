//! A scratch directory that removes itself, for the tests and benches (not a stable API).
//!
//! Written here rather than taken from the `tempfile` crate: that crate's `rustix` turns on
//! `bitflags/std`, which changes the build of faer's dependency tree, so that `cargo test`
//! would compile faer, gemm and the geokeep crates above them a second time after
//! `cargo build`. A unique directory under the system's temporary directory is all the tests
//! need.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A fresh directory, removed with everything in it when dropped.
#[derive(Debug)]
pub struct ScratchDir {
    path: PathBuf,
}

impl ScratchDir {
    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for ScratchDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// Creates a new empty directory `geokeep-<pid>-<n>-<nanos>` under the system's temporary
/// directory.
pub fn tempdir() -> std::io::Result<ScratchDir> {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!("geokeep-{}-{n}-{nanos}", std::process::id()));
    std::fs::create_dir(&path)?;
    Ok(ScratchDir { path })
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_scratch_directory_is_new_and_goes_away() {
        let a = super::tempdir().unwrap();
        let b = super::tempdir().unwrap();
        assert_ne!(a.path(), b.path());
        std::fs::write(a.path().join("x"), "1").unwrap();
        let p = a.path().to_path_buf();
        drop(a);
        assert!(!p.exists());
        assert!(b.path().is_dir());
    }
}
