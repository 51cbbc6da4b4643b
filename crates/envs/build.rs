//! Gives this crate's doc tests (which rustdoc links in a temporary folder, out of reach
//! of the workspace's relative rpath) an absolute rpath to the MuJoCo library placed by
//! `cargo xtask setup`.

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
