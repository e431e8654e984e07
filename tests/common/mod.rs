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

/// Cargo's directory for this test binary's files (under `target/`): the
/// blobs and plans every test of a run reads, written anew by each run
/// rather than left in the system's temporary directory.
pub fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
}

/// The firmware ELF for QEMU, built in release mode on first use.
pub fn elf() -> PathBuf {
    static ELF: OnceLock<PathBuf> = OnceLock::new();
    ELF.get_or_init(|| {
        // As every script builds it: `scarab firmware build` (its paths
        // remapped, so that each build of these sources is the same ELF).
        let o = Command::new(env!("CARGO_BIN_EXE_scarab"))
            .args(["firmware", "build"])
            .output()
            .expect("scarab runs");
        assert!(
            o.status.success(),
            "the firmware does not build: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        PathBuf::from(String::from_utf8(o.stdout).unwrap().trim())
    })
    .clone()
}

/// The smallest horizontal distance from `m` to the path from `start`
/// through `waypoints` to the field's goal.
pub fn closest_leg(start: [f32; 2], waypoints: &[[f32; 3]], m: [f32; 3]) -> f32 {
    let mut pts = vec![[start[0], start[1], 0.0]];
    pts.extend(waypoints.iter().copied());
    pts.push([615.0, 615.0, 0.0]);
    let mut best = f32::INFINITY;
    for w in pts.windows(2) {
        let (a, c) = (w[0], w[1]);
        let (hx, hy) = (c[0] - a[0], c[1] - a[1]);
        let l2 = hx * hx + hy * hy;
        let s = if l2 > 0.0 {
            (((m[0] - a[0]) * hx + (m[1] - a[1]) * hy) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        best = best.min((a[0] + s * hx - m[0]).hypot(a[1] + s * hy - m[1]));
    }
    best
}
