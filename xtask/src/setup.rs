//! `cargo xtask setup`: fetch, verify and place the pieces the project does not vendor.
//!
//! - MuJoCo 3.17.0 (the version `mujoco-rs` 7.0.0 wraps): the shared library and its
//!   headers, taken from the official `mujoco==3.17.0` manylinux wheel on the Python
//!   package index, into `.mujoco/lib` and `.mujoco/include`.
//! - The task models (MJCF files and meshes) of `fancy-gym==0.3.0` (MIT licence), into
//!   `assets/<task>/`.
//! - The Meta-World models (Sawyer MJCF files, meshes, textures) of `metaworld==3.1.1`
//!   (MIT licence), into `assets/metaworld/` with the wheel's folder tree kept (the XMLs
//!   include each other by relative path).
//!
//! Wheels are fetched with `python3 -m pip download` (pip knows the registry; nothing
//! here names it), kept in `.downloads/`, and verified against pinned SHA-256 digests
//! before anything is unpacked. Each component is unpacked into a temporary folder that
//! is renamed into place only when complete, and a stamp file records what was placed,
//! so a second run does nothing and an interrupted run leaves nothing half-written.

use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};
use sha2::{Digest, Sha256};

/// A pinned wheel: how to ask pip for it, the file it yields and that file's digest.
struct Wheel {
    requirement: &'static str,
    /// Extra `pip download` arguments that make the choice of file (and so its digest)
    /// independent of the local Python.
    pip_args: &'static [&'static str],
    file: &'static str,
    sha256: &'static str,
}

const MUJOCO_WHEEL: Wheel = Wheel {
    requirement: "mujoco==3.17.0",
    pip_args: &[
        "--only-binary=:all:",
        "--python-version",
        "3.11",
        "--implementation",
        "cp",
        "--abi",
        "cp311",
        "--platform",
        "manylinux_2_28_x86_64",
    ],
    file: "mujoco-3.17.0-cp311-cp311-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl",
    sha256: "d66928d86a2d1b601bbaa4dc11db50214d17d5301bb8afd84721313b67ff0874",
};

const FANCY_GYM_WHEEL: Wheel = Wheel {
    requirement: "fancy-gym==0.3.0",
    pip_args: &[],
    file: "fancy_gym-0.3.0-py3-none-any.whl",
    sha256: "04813bfc806b3cb3542464b696c33b98d44d4ca9c2f0d6194b6e5950310ee03b",
};

const METAWORLD_WHEEL: Wheel = Wheel {
    requirement: "metaworld==3.1.1",
    pip_args: &[],
    file: "metaworld-3.1.1-py3-none-any.whl",
    sha256: "99e25d9baf97f2f1a19ca89c0d2ca9c6a2b396d9a9be81729de64eedc683f0d3",
};

/// The folder of the Meta-World models inside the asset folder.
const METAWORLD_DIR: &str = "metaworld";

/// The MuJoCo library file the binaries load (its SONAME).
pub const MUJOCO_LIB: &str = "libmujoco.so.3.17.0";

/// The task folders taken from the fancy_gym wheel.
const TASKS: &[&str] = &[
    "box_pushing",
    "hopper_jump",
    "beerpong",
    "table_tennis",
    "reacher",
];

/// The model files the tasks load; setup checks each exists after placing the assets.
pub const MODEL_FILES: &[&str] = &[
    "box_pushing/box_pushing.xml",
    "hopper_jump/hopper_jump.xml",
    "beerpong/beerpong_wo_cup_big_table.xml",
    "table_tennis/xml/table_tennis_env.xml",
    "reacher/reacher_5links.xml",
    "metaworld/sawyer_xyz/sawyer_reach_v3.xml",
    "metaworld/sawyer_xyz/sawyer_push_v3.xml",
];

/// The one patch the models need under MuJoCo 3.17: `box_pushing.xml` sets
/// `<option collision="all">`, an attribute MuJoCo 3 no longer accepts. "all" was the
/// old default, so dropping the attribute keeps the physics unchanged.
const BOX_PUSHING_PATCH: (&str, &str, &str) =
    ("box_pushing/box_pushing.xml", " collision=\"all\"", "");

const STAMP: &str = ".setup-stamp";

/// Places MuJoCo and the models unless they are already in place (or `force`).
pub fn run(root: &Path, force: bool) -> Result<()> {
    let mujoco_lib = root.join(".mujoco/lib");
    match std::env::var_os("BBRL_MUJOCO_DIR") {
        Some(dir) => link_existing_mujoco(Path::new(&dir), &mujoco_lib)?,
        None => place_mujoco(root, force)?,
    }
    let default_assets = root.join("assets");
    match std::env::var_os("BBRL_ASSETS_DIR").map(PathBuf::from) {
        // `.cargo/config.toml` sets BBRL_ASSETS_DIR to the default folder for every
        // cargo-run process; only a different value is a user's own folder.
        Some(dir) if !same_path(&dir, &default_assets) => {
            check_models(&dir).with_context(|| {
                format!(
                    "BBRL_ASSETS_DIR={} is not a usable asset folder",
                    dir.display()
                )
            })?;
            eprintln!(
                "setup: using the task models in {} (BBRL_ASSETS_DIR)",
                dir.display()
            );
        }
        _ => place_assets(root, force)?,
    }
    Ok(())
}

fn same_path(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

/// Links a user's existing MuJoCo 3.17.0 into `.mujoco/lib`, where the binaries' rpath
/// and `MUJOCO_DYNAMIC_LINK_DIR` point.
fn link_existing_mujoco(dir: &Path, mujoco_lib: &Path) -> Result<()> {
    let lib = dir.join(MUJOCO_LIB);
    if !lib.is_file() {
        bail!(
            "BBRL_MUJOCO_DIR={} does not contain {MUJOCO_LIB}; point it at the `lib/` folder \
             of a MuJoCo 3.17.0 install, or unset it to let setup fetch MuJoCo",
            dir.display()
        );
    }
    let lib = lib.canonicalize()?;
    fs::create_dir_all(mujoco_lib)?;
    for name in [MUJOCO_LIB, "libmujoco.so"] {
        let link = mujoco_lib.join(name);
        if fs::symlink_metadata(&link).is_ok() {
            fs::remove_file(&link)?;
        }
        symlink(&lib, &link)?;
    }
    eprintln!("setup: MuJoCo linked from {}", dir.display());
    Ok(())
}

fn symlink(target: &Path, link: &Path) -> Result<()> {
    std::os::unix::fs::symlink(target, link)
        .with_context(|| format!("could not link {} -> {}", link.display(), target.display()))
}

fn place_mujoco(root: &Path, force: bool) -> Result<()> {
    let dest = root.join(".mujoco");
    if !force
        && stamp_matches(&dest, MUJOCO_WHEEL.sha256)
        && dest.join("lib").join(MUJOCO_LIB).is_file()
    {
        eprintln!(
            "setup: MuJoCo 3.17.0 already in place ({}); nothing to do",
            dest.display()
        );
        return Ok(());
    }
    let wheel = fetch(root, &MUJOCO_WHEEL)?;
    let tmp = fresh_dir(&root.join(".mujoco.partial"))?;
    let mut archive = open_wheel(&wheel)?;
    let mut found_lib = false;
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i)?;
        let Some(name) = entry.enclosed_name() else {
            continue;
        };
        let target = if name == Path::new("mujoco").join(MUJOCO_LIB) {
            found_lib = true;
            tmp.join("lib").join(MUJOCO_LIB)
        } else if let Ok(rest) = name.strip_prefix("mujoco/include") {
            if entry.is_dir() {
                continue;
            }
            tmp.join("include").join(rest)
        } else {
            continue;
        };
        write_entry(&mut entry, &target)?;
    }
    if !found_lib {
        bail!("{} does not contain mujoco/{MUJOCO_LIB}", wheel.display());
    }
    symlink(Path::new(MUJOCO_LIB), &tmp.join("lib/libmujoco.so"))?;
    fs::write(tmp.join(STAMP), MUJOCO_WHEEL.sha256)?;
    replace_dir(&tmp, &dest)?;
    eprintln!("setup: MuJoCo 3.17.0 placed in {}", dest.display());
    Ok(())
}

fn place_assets(root: &Path, force: bool) -> Result<()> {
    let dest = root.join("assets");
    let stamp = assets_stamp();
    if !force && stamp_matches(&dest, &stamp) && check_models(&dest).is_ok() {
        eprintln!(
            "setup: task models already in place ({}); nothing to do",
            dest.display()
        );
        return Ok(());
    }
    let wheel = fetch(root, &FANCY_GYM_WHEEL)?;
    let tmp = fresh_dir(&root.join("assets.partial"))?;
    let mut archive = open_wheel(&wheel)?;
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i)?;
        if entry.is_dir() {
            continue;
        }
        let Some(name) = entry.enclosed_name() else {
            continue;
        };
        let Ok(rest) = name.strip_prefix("fancy_gym/envs/mujoco") else {
            continue;
        };
        let mut parts = rest.components();
        let (Some(task), Some(assets)) = (parts.next(), parts.next()) else {
            continue;
        };
        let task = task.as_os_str().to_string_lossy();
        if assets.as_os_str() != "assets" || !TASKS.contains(&task.as_ref()) {
            continue;
        }
        write_entry(&mut entry, &tmp.join(task.as_ref()).join(parts.as_path()))?;
    }
    apply_patch(&tmp, BOX_PUSHING_PATCH)?;
    place_metaworld(root, &tmp.join(METAWORLD_DIR))?;
    check_models(&tmp)?;
    fs::write(tmp.join(STAMP), stamp)?;
    replace_dir(&tmp, &dest)?;
    eprintln!("setup: task models placed in {}", dest.display());
    Ok(())
}

/// The stamp of the asset folder: the digests of both model wheels, so adding or changing
/// a wheel re-places the folder.
fn assets_stamp() -> String {
    format!("{} {}", FANCY_GYM_WHEEL.sha256, METAWORLD_WHEEL.sha256)
}

/// Unpacks the Meta-World wheel's `metaworld/assets/` tree into `dest`, keeping its layout.
fn place_metaworld(root: &Path, dest: &Path) -> Result<()> {
    let wheel = fetch(root, &METAWORLD_WHEEL)?;
    let mut archive = open_wheel(&wheel)?;
    let mut files = 0usize;
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i)?;
        if entry.is_dir() {
            continue;
        }
        let Some(name) = entry.enclosed_name() else {
            continue;
        };
        let Ok(rest) = name.strip_prefix("metaworld/assets") else {
            continue;
        };
        write_entry(&mut entry, &dest.join(rest))?;
        files += 1;
    }
    if files == 0 {
        bail!("{} does not contain metaworld/assets/", wheel.display());
    }
    Ok(())
}

fn apply_patch(assets: &Path, (file, from, to): (&str, &str, &str)) -> Result<()> {
    let path = assets.join(file);
    let text = fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    if text.matches(from).count() != 1 {
        bail!("{}: expected exactly one `{from}` to patch", path.display());
    }
    fs::write(&path, text.replacen(from, to, 1))?;
    Ok(())
}

/// Checks that every model file the tasks load is present under `dir`.
pub fn check_models(dir: &Path) -> Result<()> {
    let missing: Vec<_> = MODEL_FILES
        .iter()
        .filter(|f| !dir.join(f).is_file())
        .collect();
    if !missing.is_empty() {
        bail!("missing model files under {}: {missing:?}", dir.display());
    }
    Ok(())
}

fn stamp_matches(dir: &Path, digest: &str) -> bool {
    fs::read_to_string(dir.join(STAMP)).is_ok_and(|s| s.trim() == digest)
}

/// Returns the verified wheel, downloading it with pip when it is not cached.
fn fetch(root: &Path, wheel: &Wheel) -> Result<PathBuf> {
    let downloads = root.join(".downloads");
    let path = downloads.join(wheel.file);
    if path.is_file() && sha256_file(&path)? == wheel.sha256 {
        return Ok(path);
    }
    fs::create_dir_all(&downloads)?;
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let probe = Command::new(&python)
        .args(["-m", "pip", "--version"])
        .output();
    match probe {
        Err(err) => bail!(
            "setup needs `{python}` with pip to fetch {} once, but `{python}` could not be \
             started ({err}). Install Python 3 with pip (Debian: `apt-get install python3-pip`), \
             or set BBRL_MUJOCO_DIR / BBRL_ASSETS_DIR to existing folders (see README)",
            wheel.requirement
        ),
        Ok(out) if !out.status.success() => bail!(
            "setup needs pip to fetch {} once, but `{python} -m pip` is not available. Install \
             it (Debian: `apt-get install python3-pip`), or set BBRL_MUJOCO_DIR / \
             BBRL_ASSETS_DIR to existing folders (see README)",
            wheel.requirement
        ),
        Ok(_) => {}
    }
    eprintln!("setup: fetching {} with pip", wheel.requirement);
    let out = Command::new(&python)
        .args([
            "-m",
            "pip",
            "download",
            "--no-deps",
            "--disable-pip-version-check",
        ])
        .args(wheel.pip_args)
        .arg("-d")
        .arg(&downloads)
        .arg(wheel.requirement)
        .output()
        .with_context(|| format!("could not run `{python} -m pip download`"))?;
    if !out.status.success() {
        bail!(
            "`pip download {}` failed (is the package index reachable?):\n{}",
            wheel.requirement,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    if !path.is_file() {
        bail!("pip did not produce the pinned file {}", path.display());
    }
    let actual = sha256_file(&path)?;
    if actual != wheel.sha256 {
        bail!(
            "digest mismatch for {}: expected sha256 {}, got {actual}; the file was left in \
             place for inspection and nothing was unpacked",
            path.display(),
            wheel.sha256
        );
    }
    Ok(path)
}

fn sha256_file(path: &Path) -> Result<String> {
    let mut file = fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut buf)?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

fn open_wheel(path: &Path) -> Result<zip::ZipArchive<fs::File>> {
    let file = fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    zip::ZipArchive::new(file).with_context(|| format!("{} is not a valid wheel", path.display()))
}

fn write_entry(entry: &mut impl Read, target: &Path) -> Result<()> {
    if let Some(parent) = target.parent() {
        fs::create_dir_all(parent)?;
    }
    let mut out =
        fs::File::create(target).with_context(|| format!("creating {}", target.display()))?;
    std::io::copy(entry, &mut out)?;
    Ok(())
}

fn fresh_dir(path: &Path) -> Result<PathBuf> {
    if path.exists() {
        fs::remove_dir_all(path)?;
    }
    fs::create_dir_all(path)?;
    Ok(path.to_path_buf())
}

/// Moves a completed folder into place, replacing what was there.
fn replace_dir(tmp: &Path, dest: &Path) -> Result<()> {
    if fs::symlink_metadata(dest).is_ok() {
        fs::remove_dir_all(dest).with_context(|| format!("removing old {}", dest.display()))?;
    }
    fs::rename(tmp, dest).with_context(|| format!("moving {} into place", dest.display()))
}
