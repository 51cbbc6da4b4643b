//! The loading of a Meta-World model with the mocap weld fix, compiled once per process.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use mujoco_rs::prelude::{MjModel, MjSpec, MjtEq};

use crate::EnvError;
use crate::assets;

/// The first 11 entries of the mocap weld's `eq_data`: anchor, relative position,
/// relative quaternion, torque scale.
pub const WELD_EQ_DATA: [f64; 11] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 5.0];
fn fixed_models() -> &'static Mutex<HashMap<&'static str, Arc<MjModel>>> {
    static CACHE: OnceLock<Mutex<HashMap<&'static str, Arc<MjModel>>>> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

/// Compiles a Meta-World model with the weld fix (once per process; later calls return
/// the cached model). Fails if the model has no weld equality.
pub fn load_fixed_model(relative: &'static str) -> Result<Arc<MjModel>, EnvError> {
    let mut guard = fixed_models()
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some(m) = guard.get(relative) {
        return Ok(Arc::clone(m));
    }
    let path = assets::model_path(relative)?;
    let err = |message: String| EnvError::ModelLoad {
        path: path.clone(),
        message,
    };
    let mut spec = MjSpec::from_xml(&path).map_err(|e| err(e.to_string()))?;
    let mut welds = 0;
    for eq in spec.equality_iter_mut() {
        if eq.type_() == MjtEq::mjEQ_WELD {
            eq.data_mut()[..WELD_EQ_DATA.len()].copy_from_slice(&WELD_EQ_DATA);
            welds += 1;
        }
    }
    if welds == 0 {
        return Err(EnvError::MissingElement {
            model: relative.to_string(),
            kind: "equality",
            name: "mocap weld".to_string(),
        });
    }
    let model = Arc::new(spec.compile().map_err(|e| err(e.to_string()))?);
    guard.insert(relative, Arc::clone(&model));
    Ok(model)
}
