//! Puts the memory map of the chosen part where `link.x` finds it.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let map = if env::var_os("CARGO_FEATURE_STM32F405").is_some() {
        "memory-stm32f405.x"
    } else {
        "memory-qemu.x"
    };
    fs::copy(map, out.join("memory.x")).expect("memory map exists");
    println!("cargo:rustc-link-search={}", out.display());
    // defmt's log sections, for the firmware binary only (not for build scripts or tests).
    println!("cargo:rustc-link-arg-bins=-Tdefmt.x");
    println!("cargo:rerun-if-changed={map}");
    println!("cargo:rerun-if-changed=build.rs");
}
