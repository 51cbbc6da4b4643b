//! Checks that MuJoCo is in place before anything links it, and gives this crate's doc
//! tests (which rustdoc links in a temporary folder, out of reach of the workspace's
//! relative rpath) an absolute rpath to the library placed by `cargo xtask setup`.

const LIB: &str = "libmujoco.so.3.17.0";

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") else {
        panic!(
            "MUJOCO_DYNAMIC_LINK_DIR is not set; build inside the workspace (its \
             .cargo/config.toml sets it) after running `cargo xtask setup`"
        );
    };
    let lib = std::path::Path::new(&dir).join(LIB);
    // Re-run when the library appears, disappears or changes, so that a deleted library
    // is reported here rather than as a loader error when a test binary starts.
    println!("cargo::rerun-if-changed={}", lib.display());
    if !lib.is_file() {
        panic!(
            "MuJoCo 3.17.0 is missing: {} does not exist. Run `cargo xtask setup` (or set \
             BBRL_MUJOCO_DIR to an existing MuJoCo 3.17.0 lib/ folder and run it).",
            lib.display()
        );
    }
    println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
}
