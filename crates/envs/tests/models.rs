//! Every model the tasks use loads with MuJoCo 3.17 and steps; their file digests are
//! available for provenance.

use envs::assets::{self, model_files};
use mujoco_rs::prelude::MjData;

/// Substeps simulated per model.
const SUBSTEPS: usize = 200;

#[test]
fn mujoco_library_is_where_the_build_expects_it() {
    let lib = assets::mujoco_library_path().expect("run `cargo xtask setup`");
    assert!(lib.ends_with(assets::MUJOCO_LIBRARY), "{}", lib.display());
}

#[test]
fn every_model_loads_and_steps() {
    for file in model_files::ALL {
        let model = assets::load_model(file).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(model.nu() > 0, "{file}: no actuators");
        let mut data = MjData::new(&*model);
        data.forward();
        for _ in 0..SUBSTEPS {
            data.step();
        }
        let bad = data
            .qpos()
            .iter()
            .chain(data.qvel())
            .filter(|x| !x.is_finite())
            .count();
        assert_eq!(
            bad, 0,
            "{file}: {bad} non-finite state entries after {SUBSTEPS} substeps"
        );
        let expected_time = SUBSTEPS as f64 * model.opt().timestep;
        assert!(
            (data.time() - expected_time).abs() < 1e-9,
            "{file}: time {} instead of {expected_time} (MuJoCo reset the simulation)",
            data.time()
        );
        // The cache hands out the same parsed model.
        let again = assets::load_model(file).expect("cached");
        assert!(std::sync::Arc::ptr_eq(&model, &again), "{file}: not cached");
    }
}

#[test]
fn model_digests_cover_every_loaded_file() {
    for file in model_files::ALL {
        let digests = assets::model_file_digests(file).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(digests[0].0.ends_with(file), "{file}: model file not first");
        for (path, hex) in &digests {
            assert!(path.is_file(), "{}", path.display());
            assert_eq!(hex.len(), 64, "{}", path.display());
            assert!(
                hex.bytes()
                    .all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase())
            );
        }
        let mut paths: Vec<_> = digests.iter().map(|d| &d.0).collect();
        paths.sort();
        paths.dedup();
        assert_eq!(paths.len(), digests.len(), "{file}: a file is listed twice");
    }
    // Box pushing: the main file, its three includes and the ten Panda meshes.
    let bp = assets::model_file_digests(model_files::BOX_PUSHING).expect("box pushing");
    assert_eq!(
        bp.len(),
        14,
        "{:#?}",
        bp.iter().map(|d| &d.0).collect::<Vec<_>>()
    );
    assert!(bp.iter().any(|d| d.0.ends_with("meshes/panda/link0v.stl")));
    // Through the registry, by task name.
    let by_name = envs::model_files_sha256("box_pushing_dense_bb").expect("registered");
    assert_eq!(by_name, bp);
}
