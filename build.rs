//! Bakes the location of the fetched native libraries into every binary of the crate.
//!
//! mujoco-rs links `libmujoco.so` dynamically but adds no run path, so without this
//! the binaries would fail to start unless LD_LIBRARY_PATH were set by hand.
use std::path::PathBuf;

fn main() {
    println!("cargo::rerun-if-env-changed=LANGGRASP_DEPS_DIR");
    println!("cargo::rerun-if-changed=build.rs");
    let deps = std::env::var("LANGGRASP_DEPS_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|_| {
            PathBuf::from(
                std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"),
            )
            .join(".deps")
        });
    let mujoco_lib = deps.join("mujoco").join("lib");
    if !mujoco_lib.join("libmujoco.so").is_file() {
        println!(
            "cargo::error=MuJoCo is missing from {}: run `make deps` first",
            mujoco_lib.display()
        );
        return;
    }
    println!("cargo::rustc-link-arg=-Wl,-rpath,{}", mujoco_lib.display());
    println!("cargo::rustc-env=LANGGRASP_DEPS_DIR={}", deps.display());
}
