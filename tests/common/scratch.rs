//! A test's own directory of files, shared by every end-to-end test binary
//! (each includes this file as `mod scratch`).
//!
//! A scenario, a blob, its plan and its exports come to megabytes a test, and
//! the suite runs dozens: the directory is removed when the test passes, and
//! kept when it fails (the drop runs while panicking), so what failed can be
//! read. Its name carries the tag and the process, so parallel tests and
//! parallel runs do not share one.

use std::ops::Deref;
use std::path::{Path, PathBuf};

/// A fresh directory, removed on drop unless the test is failing.
pub struct Scratch(PathBuf);

impl Scratch {
    /// An empty `scarab-{tag}-{pid}` in the system's temporary directory.
    pub fn new(tag: &str) -> Self {
        let d = std::env::temp_dir().join(format!("scarab-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("the temporary directory is writable");
        Scratch(d)
    }
}

impl Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept the failing test's files in {}", self.0.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}
