//! Checks that the MuJoCo library is in place and records an absolute rpath to it.
//!
//! mujoco-rs's own build script only re-runs when environment variables change, so on an
//! existing target folder a missing library would show up only as a loader error at run
//! time. This script re-runs when the library file changes or disappears, and fails the
//! build with the command that fixes it. The absolute rpath lets doc tests (linked in a
//! temporary folder) and binaries in a target folder outside the workspace find MuJoCo.

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    println!("cargo::rerun-if-changed=build.rs");
    let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") else {
        println!(
            "cargo::error=MUJOCO_DYNAMIC_LINK_DIR is not set; run `cargo xtask setup` \
             (it is set by .cargo/config.toml in the workspace)"
        );
        return;
    };
    let lib = std::path::Path::new(&dir).join("libmujoco.so.3.17.0");
    println!("cargo::rerun-if-changed={}", lib.display());
    if !lib.is_file() {
        println!(
            "cargo::error=MuJoCo library `{}` does not exist; run `cargo xtask setup` \
             (or set BBRL_MUJOCO_DIR to an existing MuJoCo 3.17.0 `lib/` folder)",
            lib.display()
        );
        return;
    }
    println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
}
