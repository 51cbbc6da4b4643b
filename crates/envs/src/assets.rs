//! Finding, loading and fingerprinting the task models.
//!
//! The models are not part of the repository: `cargo xtask setup` unpacks them into the
//! workspace's `assets/` folder, and `.cargo/config.toml` passes that folder to the build
//! as `BBRL_ASSETS_DIR`. A run-time `BBRL_ASSETS_DIR` takes precedence, so a built binary
//! can be pointed at another copy. Every failure names the path that is missing and the
//! command that fixes it.
//!
//! Parsed models are cached per absolute path for the life of the process: parsing the
//! box-pushing XML with its meshes takes tens of milliseconds, copying a parsed model
//! (`mj_copyModel`) a fraction of that, and every worker of a parallel rollout needs one.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use mujoco_rs::prelude::MjModel;
use sha2::{Digest, Sha256};

use crate::EnvError;

/// The environment variable naming the asset folder (build time and run time).
pub const ASSETS_ENV: &str = "BBRL_ASSETS_DIR";

/// The MuJoCo library file the build links against (its SONAME).
pub const MUJOCO_LIBRARY: &str = "libmujoco.so.3.17.0";

/// Model files of every task family, relative to the asset folder.
pub mod model_files {
    /// Box pushing: Franka Panda with a rod, the box and the lab surroundings.
    pub const BOX_PUSHING: &str = "box_pushing/box_pushing.xml";
    /// The 5-link planar reacher.
    pub const REACHER_5: &str = "reacher/reacher_5links.xml";
    /// The hopper of the jumping task.
    pub const HOPPER_JUMP: &str = "hopper_jump/hopper_jump.xml";
    /// Beer pong: Barrett WAM, ball and cup on the big table.
    pub const BEER_PONG: &str = "beerpong/beerpong_wo_cup_big_table.xml";
    /// Table tennis: Barrett WAM with a bat, table and ball.
    pub const TABLE_TENNIS: &str = "table_tennis/xml/table_tennis_env.xml";
    /// Meta-World reach (`reach-v3`): the Sawyer with a puck and a goal site.
    pub const METAWORLD_REACH: &str = "metaworld/sawyer_xyz/sawyer_reach_v3.xml";
    /// Meta-World push (`push-v3`).
    pub const METAWORLD_PUSH: &str = "metaworld/sawyer_xyz/sawyer_push_v3.xml";
    /// Meta-World pick-place (`pick-place-v3`).
    pub const METAWORLD_PICK_PLACE: &str = "metaworld/sawyer_xyz/sawyer_pick_place_v3.xml";
    /// Meta-World door-open (`door-open-v3`): the door with a handle on a hinge.
    pub const METAWORLD_DOOR: &str = "metaworld/sawyer_xyz/sawyer_door_pull.xml";
    /// Meta-World drawer-close (`drawer-close-v3`).
    pub const METAWORLD_DRAWER: &str = "metaworld/sawyer_xyz/sawyer_drawer.xml";
    /// Meta-World button-press (`button-press-v3`).
    pub const METAWORLD_BUTTON_PRESS: &str = "metaworld/sawyer_xyz/sawyer_button_press.xml";
    /// Meta-World window-open (`window-open-v3`): the horizontally sliding window.
    pub const METAWORLD_WINDOW: &str = "metaworld/sawyer_xyz/sawyer_window_horizontal.xml";
    /// Meta-World peg-insert-side (`peg-insert-side-v3`).
    pub const METAWORLD_PEG_INSERT_SIDE: &str =
        "metaworld/sawyer_xyz/sawyer_peg_insertion_side.xml";
    /// Meta-World reach-wall (`reach-wall-v3`): reach with a wall between hand and goal.
    pub const METAWORLD_REACH_WALL: &str = "metaworld/sawyer_xyz/sawyer_reach_wall_v3.xml";
    /// Meta-World push-wall (`push-wall-v3`).
    pub const METAWORLD_PUSH_WALL: &str = "metaworld/sawyer_xyz/sawyer_push_wall_v3.xml";
    /// Meta-World pick-place-wall (`pick-place-wall-v3`).
    pub const METAWORLD_PICK_PLACE_WALL: &str =
        "metaworld/sawyer_xyz/sawyer_pick_place_wall_v3.xml";
    /// Meta-World button-press-wall (`button-press-wall-v3`).
    pub const METAWORLD_BUTTON_PRESS_WALL: &str =
        "metaworld/sawyer_xyz/sawyer_button_press_wall.xml";
    /// Meta-World button-press-topdown (`button-press-topdown-v3`).
    pub const METAWORLD_BUTTON_PRESS_TOPDOWN: &str =
        "metaworld/sawyer_xyz/sawyer_button_press_topdown.xml";
    /// Meta-World button-press-topdown-wall (`button-press-topdown-wall-v3`).
    pub const METAWORLD_BUTTON_PRESS_TOPDOWN_WALL: &str =
        "metaworld/sawyer_xyz/sawyer_button_press_topdown_wall.xml";
    /// Meta-World plate-slide (`plate-slide-v3`): a puck on two slides, a goal in a slot.
    pub const METAWORLD_PLATE_SLIDE: &str = "metaworld/sawyer_xyz/sawyer_plate_slide.xml";
    /// Meta-World handle-press (`handle-press-v3`).
    pub const METAWORLD_HANDLE_PRESS: &str = "metaworld/sawyer_xyz/sawyer_handle_press.xml";
    /// Meta-World handle-press-side (`handle-press-side-v3`): the handle box turned by 90°.
    pub const METAWORLD_HANDLE_PRESS_SIDE: &str =
        "metaworld/sawyer_xyz/sawyer_handle_press_sideways.xml";
    /// Meta-World plate-slide-side and plate-slide-back-side: the goal slot beside the plate.
    pub const METAWORLD_PLATE_SLIDE_SIDE: &str =
        "metaworld/sawyer_xyz/sawyer_plate_slide_sideway.xml";
    /// Meta-World block in a hole (`pick-out-of-hole-v3`).
    pub const METAWORLD_PICK_OUT_OF_HOLE: &str = "metaworld/sawyer_xyz/sawyer_pick_out_of_hole.xml";
    /// Meta-World table with a hole and a block (`hand-insert-v3`).
    pub const METAWORLD_TABLE_WITH_HOLE: &str = "metaworld/sawyer_xyz/sawyer_table_with_hole.xml";
    /// Meta-World dial (`dial-turn-v3`).
    pub const METAWORLD_DIAL: &str = "metaworld/sawyer_xyz/sawyer_dial.xml";
    /// Meta-World faucet (`faucet-open-v3`, `faucet-close-v3`).
    pub const METAWORLD_FAUCET: &str = "metaworld/sawyer_xyz/sawyer_faucet.xml";
    /// Meta-World coffee machine with a mug (`coffee-button-v3`).
    pub const METAWORLD_COFFEE: &str = "metaworld/sawyer_xyz/sawyer_coffee.xml";
    /// Meta-World push-back (`push-back-v3`).
    pub const METAWORLD_PUSH_BACK: &str = "metaworld/sawyer_xyz/sawyer_push_back_v3.xml";
    /// Meta-World sweep (`sweep-v3`).
    pub const METAWORLD_SWEEP: &str = "metaworld/sawyer_xyz/sawyer_sweep_v3.xml";
    /// Meta-World soccer ball and goal (`soccer-v3`).
    pub const METAWORLD_SOCCER: &str = "metaworld/sawyer_xyz/sawyer_soccer.xml";
    /// Meta-World stick and thermos (`stick-push-v3`, `stick-pull-v3`).
    pub const METAWORLD_STICK: &str = "metaworld/sawyer_xyz/sawyer_stick_obj.xml";
    /// Meta-World basketball and hoop (`basketball-v3`).
    pub const METAWORLD_BASKETBALL: &str = "metaworld/sawyer_xyz/sawyer_basketball.xml";
    /// Meta-World two bins and a cube (`bin-picking-v3`).
    pub const METAWORLD_BIN_PICKING: &str = "metaworld/sawyer_xyz/sawyer_bin_picking.xml";
    /// Meta-World door with a lock bar (`door-lock-v3`, `door-unlock-v3`).
    pub const METAWORLD_DOOR_LOCK: &str = "metaworld/sawyer_xyz/sawyer_door_lock.xml";
    /// Meta-World box with a loose lid (`box-close-v3`).
    pub const METAWORLD_BOX: &str = "metaworld/sawyer_xyz/sawyer_box.xml";
    /// Meta-World plug in a wall socket (`peg-unplug-side-v3`).
    pub const METAWORLD_PEG_UNPLUG_SIDE: &str = "metaworld/sawyer_xyz/sawyer_peg_unplug_side.xml";
    /// Meta-World block and shelf (`shelf-place-v3`).
    pub const METAWORLD_SHELF_PLACE: &str = "metaworld/sawyer_xyz/sawyer_shelf_placing.xml";
    /// Meta-World hammer, nail and block (`hammer-v3`).
    pub const METAWORLD_HAMMER: &str = "metaworld/sawyer_xyz/sawyer_hammer.xml";
    /// Meta-World lever (`lever-pull-v3`).
    pub const METAWORLD_LEVER_PULL: &str = "metaworld/sawyer_xyz/sawyer_lever_pull.xml";
    /// Meta-World nut and peg (`disassemble-v3`, `assembly-v3`).
    pub const METAWORLD_ASSEMBLY: &str = "metaworld/sawyer_xyz/sawyer_assembly_peg.xml";
    /// Every Meta-World model file the project uses (drawer-open, window-close,
    /// door-close and plate-slide-back share the drawer, window, door and plate models).
    pub const METAWORLD_ALL: [&str; 36] = [
        METAWORLD_PICK_OUT_OF_HOLE,
        METAWORLD_TABLE_WITH_HOLE,
        METAWORLD_DIAL,
        METAWORLD_FAUCET,
        METAWORLD_COFFEE,
        METAWORLD_HANDLE_PRESS_SIDE,
        METAWORLD_PLATE_SLIDE_SIDE,
        METAWORLD_PLATE_SLIDE,
        METAWORLD_HANDLE_PRESS,
        METAWORLD_BUTTON_PRESS_WALL,
        METAWORLD_BUTTON_PRESS_TOPDOWN,
        METAWORLD_BUTTON_PRESS_TOPDOWN_WALL,
        METAWORLD_REACH_WALL,
        METAWORLD_PUSH_WALL,
        METAWORLD_PICK_PLACE_WALL,
        METAWORLD_REACH,
        METAWORLD_PUSH,
        METAWORLD_PICK_PLACE,
        METAWORLD_DOOR,
        METAWORLD_DRAWER,
        METAWORLD_BUTTON_PRESS,
        METAWORLD_WINDOW,
        METAWORLD_PEG_INSERT_SIDE,
        METAWORLD_PUSH_BACK,
        METAWORLD_SWEEP,
        METAWORLD_SOCCER,
        METAWORLD_STICK,
        METAWORLD_BASKETBALL,
        METAWORLD_BIN_PICKING,
        METAWORLD_DOOR_LOCK,
        METAWORLD_BOX,
        METAWORLD_PEG_UNPLUG_SIDE,
        METAWORLD_SHELF_PLACE,
        METAWORLD_HAMMER,
        METAWORLD_LEVER_PULL,
        METAWORLD_ASSEMBLY,
    ];
    /// Every model file of the other task families.
    pub const ALL: [&str; 5] = [BOX_PUSHING, REACHER_5, HOPPER_JUMP, BEER_PONG, TABLE_TENNIS];
}

/// The asset folder: the run-time `BBRL_ASSETS_DIR` if set, else the one given at build
/// time. Fails if neither is set or the folder does not exist.
pub fn assets_dir() -> Result<PathBuf, EnvError> {
    resolve_assets_dir(std::env::var_os(ASSETS_ENV), option_env!("BBRL_ASSETS_DIR"))
}

/// [`assets_dir`] with its two sources given explicitly (run time first).
fn resolve_assets_dir(
    runtime: Option<std::ffi::OsString>,
    build_time: Option<&str>,
) -> Result<PathBuf, EnvError> {
    let dir = match runtime {
        Some(v) if !v.is_empty() => PathBuf::from(v),
        _ => match build_time {
            Some(v) if !v.is_empty() => PathBuf::from(v),
            _ => return Err(EnvError::AssetsDirUnset),
        },
    };
    if dir.is_dir() {
        Ok(dir)
    } else {
        Err(EnvError::AssetsDirMissing { path: dir })
    }
}

/// The absolute path of a model file given relative to the asset folder; fails if the
/// file does not exist.
pub fn model_path(relative: &str) -> Result<PathBuf, EnvError> {
    model_path_in(&assets_dir()?, relative)
}

/// [`model_path`] inside an explicit asset folder.
pub fn model_path_in(dir: &Path, relative: &str) -> Result<PathBuf, EnvError> {
    let path = dir.join(relative);
    if path.is_file() {
        Ok(path)
    } else {
        Err(EnvError::ModelFileMissing { path })
    }
}

/// Where the build expects the MuJoCo library (`MUJOCO_DYNAMIC_LINK_DIR` at build time,
/// or `BBRL_MUJOCO_DIR` at run time); fails, naming the path, if the file is not there.
///
/// A binary that is running has found *a* MuJoCo library, so this check is for setup
/// diagnostics and provenance (which library file a run used).
pub fn mujoco_library_path() -> Result<PathBuf, EnvError> {
    let dir = match std::env::var_os("BBRL_MUJOCO_DIR") {
        Some(v) if !v.is_empty() => PathBuf::from(v),
        _ => PathBuf::from(option_env!("MUJOCO_DYNAMIC_LINK_DIR").unwrap_or(".mujoco/lib")),
    };
    let path = dir.join(MUJOCO_LIBRARY);
    if path.is_file() {
        Ok(path)
    } else {
        Err(EnvError::MujocoLibraryMissing { path })
    }
}

fn cache() -> &'static Mutex<HashMap<PathBuf, Arc<MjModel>>> {
    static CACHE: OnceLock<Mutex<HashMap<PathBuf, Arc<MjModel>>>> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

/// Loads a model file (relative to the asset folder) with MuJoCo, once per process; later
/// calls return the cached model. Clone it (`MjModel::try_clone`) to edit it.
pub fn load_model(relative: &str) -> Result<Arc<MjModel>, EnvError> {
    let path = model_path(relative)?;
    let mut guard = cache()
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some(model) = guard.get(&path) {
        return Ok(Arc::clone(model));
    }
    // Check the included files too, so a half-unpacked asset folder gives a clear error
    // rather than MuJoCo's message about some mesh.
    for file in model_file_list(&path)? {
        if !file.is_file() {
            return Err(EnvError::ModelFileMissing { path: file });
        }
    }
    let model = MjModel::from_xml(&path).map_err(|e| EnvError::ModelLoad {
        path: path.clone(),
        message: e.to_string(),
    })?;
    let model = Arc::new(model);
    guard.insert(path, Arc::clone(&model));
    Ok(model)
}

/// A private, editable copy of a model file (for tasks that move bodies per episode).
pub fn load_model_copy(relative: &str) -> Result<Box<MjModel>, EnvError> {
    let shared = load_model(relative)?;
    Ok(Box::new(MjModel::clone(&shared)))
}

/// SHA-256 (lower-case hex) of every file a model loads: the model file, the files it
/// includes and the meshes, textures and height fields they reference, in a stable order
/// (the model file first, then the order of appearance).
pub fn model_file_digests(relative: &str) -> Result<Vec<(PathBuf, String)>, EnvError> {
    let path = model_path(relative)?;
    model_file_list(&path)?
        .into_iter()
        .map(|file| {
            let bytes = std::fs::read(&file).map_err(|e| match e.kind() {
                std::io::ErrorKind::NotFound => EnvError::ModelFileMissing { path: file.clone() },
                _ => EnvError::Io {
                    path: file.clone(),
                    message: e.to_string(),
                },
            })?;
            Ok((file, hex(&Sha256::digest(&bytes))))
        })
        .collect()
}

fn hex(bytes: &[u8]) -> String {
    use std::fmt::Write;
    bytes
        .iter()
        .fold(String::with_capacity(2 * bytes.len()), |mut s, b| {
            let _ = write!(s, "{b:02x}");
            s
        })
}

/// Every file MuJoCo reads for the model at `main`: the file itself, recursively the
/// `<include file=…>`s, and the `file=` attributes of asset elements resolved against the
/// compiler's `meshdir`/`texturedir`/`assetdir`. As in MuJoCo, all relative paths are
/// relative to the main file's folder, and the last compiler setting wins.
fn model_file_list(main: &Path) -> Result<Vec<PathBuf>, EnvError> {
    let root = main.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut xml_files = vec![main.to_path_buf()];
    let mut asset_refs: Vec<(String, String)> = Vec::new(); // (element, file)
    let (mut meshdir, mut texturedir, mut assetdir) = (None, None, None);
    let mut i = 0;
    while i < xml_files.len() {
        let file = xml_files[i].clone();
        i += 1;
        let text = std::fs::read_to_string(&file).map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => EnvError::ModelFileMissing { path: file.clone() },
            _ => EnvError::Io {
                path: file.clone(),
                message: e.to_string(),
            },
        })?;
        for tag in xml_tags(&strip_comments(&text)) {
            match tag.name {
                "include" => {
                    if let Some(f) = tag.attr("file") {
                        let p = root.join(f);
                        if !xml_files.contains(&p) {
                            xml_files.push(p);
                        }
                    }
                }
                "compiler" => {
                    if let Some(d) = tag.attr("meshdir") {
                        meshdir = Some(d.to_string());
                    }
                    if let Some(d) = tag.attr("texturedir") {
                        texturedir = Some(d.to_string());
                    }
                    if let Some(d) = tag.attr("assetdir") {
                        assetdir = Some(d.to_string());
                    }
                }
                name => {
                    if let Some(f) = tag.attr("file") {
                        asset_refs.push((name.to_string(), f.to_string()));
                    }
                }
            }
        }
    }
    let mut out = xml_files;
    for (element, file) in asset_refs {
        let dir = match element.as_str() {
            "mesh" | "skin" | "hfield" => meshdir.as_ref().or(assetdir.as_ref()),
            "texture" => texturedir.as_ref().or(assetdir.as_ref()),
            _ => assetdir.as_ref(),
        };
        let p = match dir {
            Some(d) => root.join(d).join(&file),
            None => root.join(&file),
        };
        let p = normalize(&p);
        if !out.contains(&p) {
            out.push(p);
        }
    }
    Ok(out.iter().map(|p| normalize(p)).collect())
}

/// Removes `.` components (e.g. `./meshes/`), so the same file is listed once.
fn normalize(p: &Path) -> PathBuf {
    p.components()
        .filter(|c| !matches!(c, std::path::Component::CurDir))
        .collect()
}

fn strip_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find("<!--") {
        out.push_str(&rest[..start]);
        match rest[start..].find("-->") {
            Some(end) => rest = &rest[start + end + 3..],
            None => return out,
        }
    }
    out.push_str(rest);
    out
}

/// One start tag: its name and the raw text of its attributes.
struct Tag<'a> {
    name: &'a str,
    attrs: &'a str,
}

impl<'a> Tag<'a> {
    /// The value of attribute `key` (quoted with `"` or `'`).
    fn attr(&self, key: &str) -> Option<&'a str> {
        let mut rest = self.attrs;
        loop {
            let pos = rest.find(key)?;
            let before_ok = pos == 0 || rest.as_bytes()[pos - 1].is_ascii_whitespace();
            let after = rest[pos + key.len()..].trim_start();
            if before_ok && let Some(after_eq) = after.strip_prefix('=') {
                let after_eq = after_eq.trim_start();
                let quote = after_eq.chars().next()?;
                if quote == '"' || quote == '\'' {
                    let body = &after_eq[1..];
                    let end = body.find(quote)?;
                    return Some(&body[..end]);
                }
            }
            rest = &rest[pos + key.len()..];
        }
    }
}

/// The start (and self-closing) tags of an XML text, without validation.
fn xml_tags(text: &str) -> Vec<Tag<'_>> {
    let mut tags = Vec::new();
    let mut rest = text;
    while let Some(start) = rest.find('<') {
        let after = &rest[start + 1..];
        let Some(end) = after.find('>') else { break };
        let inner = &after[..end];
        rest = &after[end + 1..];
        if inner.starts_with('/') || inner.starts_with('?') || inner.starts_with('!') {
            continue;
        }
        let name_end = inner
            .find(|c: char| c.is_ascii_whitespace() || c == '/')
            .unwrap_or(inner.len());
        tags.push(Tag {
            name: &inner[..name_end],
            attrs: &inner[name_end..],
        });
    }
    tags
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attributes_and_comments_are_parsed() {
        let xml = "<a><!-- <include file=\"no.xml\"/> --><include file='yes.xml'/>\
                   <mesh name=\"m\" file=\"m.stl\" /><compiler meshdir=\"./meshes/\"/></a>";
        let stripped = strip_comments(xml);
        let tags = xml_tags(&stripped);
        let names: Vec<_> = tags.iter().map(|t| t.name).collect();
        assert_eq!(names, ["a", "include", "mesh", "compiler"]);
        assert_eq!(tags[1].attr("file"), Some("yes.xml"));
        assert_eq!(tags[2].attr("file"), Some("m.stl"));
        assert_eq!(tags[2].attr("name"), Some("m"));
        assert_eq!(tags[3].attr("meshdir"), Some("./meshes/"));
        assert_eq!(tags[3].attr("dir"), None);
    }

    #[test]
    fn missing_folders_and_files_name_the_path_and_the_fix() {
        let missing = "/nonexistent/bbrl-assets";
        let err = resolve_assets_dir(Some(missing.into()), Some("/also/missing")).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, EnvError::AssetsDirMissing { .. }), "{err:?}");
        assert!(
            msg.contains(missing) && msg.contains("cargo xtask setup"),
            "{msg}"
        );
        // The run-time value wins over the build-time one; an empty one is ignored.
        let err = resolve_assets_dir(Some("".into()), Some(missing)).unwrap_err();
        assert!(err.to_string().contains(missing), "{err}");
        assert!(matches!(
            resolve_assets_dir(None, None),
            Err(EnvError::AssetsDirUnset)
        ));
        let dir = resolve_assets_dir(None, option_env!("BBRL_ASSETS_DIR")).expect("assets set up");
        let err = model_path_in(&dir, "no_such_task/model.xml").unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, EnvError::ModelFileMissing { .. }), "{err:?}");
        assert!(
            msg.contains("no_such_task/model.xml") && msg.contains("cargo xtask setup"),
            "{msg}"
        );
    }

    #[test]
    fn hex_encodes_lower_case() {
        assert_eq!(hex(&[0x00, 0xab, 0x7f]), "00ab7f");
    }
}
