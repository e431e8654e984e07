//! What the firmware-facing end-to-end tests (`firmware.rs`, `companion.rs`)
//! share: the repository root and the firmware ELF, built once per test
//! binary.

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

/// The repository's root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The firmware ELF for QEMU, built in release mode on first use.
pub fn elf() -> PathBuf {
    static ELF: OnceLock<PathBuf> = OnceLock::new();
    ELF.get_or_init(|| {
        // The firmware is its own workspace with its own target directory,
        // whatever CARGO_TARGET_DIR says for the host.
        let st = Command::new(env!("CARGO"))
            .args(["build", "--release", "--quiet", "--target-dir"])
            .arg(root().join("firmware/target"))
            .env_remove("CARGO_TARGET_DIR")
            .current_dir(root().join("firmware"))
            .status()
            .expect("cargo runs");
        assert!(st.success(), "the firmware does not build");
        root().join("firmware/target/thumbv7em-none-eabihf/release/scarab-firmware")
    })
    .clone()
}
