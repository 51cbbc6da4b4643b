//! The serialized form of the three generator configurations: the exact JSON and TOML
//! texts of default and fully set configurations, and the exact messages of refused
//! input. The texts are the flat rows of the task tables; the Rust layout behind them may
//! change, these bytes may not.

use movprim::MpConfig;

/// Every row of each generator set away from its default.
const FULL: [&str; 3] = [
    r#"{"kind": "promp", "num_dof": 3, "num_basis": 4, "num_basis_zero_start": 2,
        "num_basis_zero_goal": 1, "basis_bandwidth_factor": 2.5, "weight_scale": 7.0,
        "tau": 1.5, "delay": 0.1, "learn_tau": true, "learn_delay": true,
        "tau_bounds": [0.5, 1.9], "delay_bounds": [0.0, 0.4], "duration": 1.8, "dt": 0.01}"#,
    r#"{"kind": "dmp", "num_dof": 2, "num_basis": 6, "num_basis_zero_start": 1,
        "num_basis_zero_goal": 1, "basis_bandwidth_factor": 2.0, "weight_scale": 50.0,
        "goal_scale": 0.5, "alpha": 20.0, "alpha_phase": 2.0, "tau": 1.2, "delay": 0.2,
        "learn_tau": true, "learn_delay": false, "tau_bounds": [0.4, 2.0],
        "delay_bounds": [0.1, 0.5], "duration": 2.5, "dt": 0.05}"#,
    r#"{"kind": "prodmp", "num_dof": 7, "num_basis": 3, "num_basis_zero_start": 1,
        "num_basis_zero_goal": 2, "basis_bandwidth_factor": 1.5, "weight_scale": 0.3,
        "goal_scale": 2.0, "alpha": 15.0, "alpha_phase": 4.0, "tau": 0.9, "delay": 0.05,
        "learn_tau": false, "learn_delay": true, "tau_bounds": [0.2, 1.0],
        "delay_bounds": [0.0, 0.3], "duration": 1.0, "dt": 0.002, "basis_dt": 0.004,
        "relative_goal": true, "disable_goal": true, "auto_scale_basis": true}"#,
];

fn configs() -> Vec<MpConfig> {
    let mut out: Vec<MpConfig> = ["promp", "dmp", "prodmp"]
        .iter()
        .map(|k| serde_json::from_str(&format!(r#"{{"kind": "{k}"}}"#)).expect("default"))
        .collect();
    out.extend(
        FULL.iter()
            .map(|j| serde_json::from_str::<MpConfig>(j).expect("full")),
    );
    out
}

/// JSON of the three defaults, then of the three fully set configurations.
const JSON: [&str; 6] = [
    "{\"kind\":\"promp\",\"num_dof\":1,\"num_basis\":5,\"num_basis_zero_start\":1,\"num_basis_zero_goal\":0,\"basis_bandwidth_factor\":3.0,\"weight_scale\":1.0,\"tau\":null,\"delay\":0.0,\"learn_tau\":false,\"learn_delay\":false,\"tau_bounds\":null,\"delay_bounds\":null,\"duration\":2.0,\"dt\":0.02}",
    "{\"kind\":\"dmp\",\"num_dof\":1,\"num_basis\":5,\"num_basis_zero_start\":0,\"num_basis_zero_goal\":0,\"basis_bandwidth_factor\":3.0,\"weight_scale\":1.0,\"goal_scale\":1.0,\"alpha\":25.0,\"alpha_phase\":3.0,\"tau\":null,\"delay\":0.0,\"learn_tau\":false,\"learn_delay\":false,\"tau_bounds\":null,\"delay_bounds\":null,\"duration\":2.0,\"dt\":0.02}",
    "{\"kind\":\"prodmp\",\"num_dof\":1,\"num_basis\":5,\"num_basis_zero_start\":0,\"num_basis_zero_goal\":0,\"basis_bandwidth_factor\":3.0,\"weight_scale\":1.0,\"goal_scale\":1.0,\"alpha\":10.0,\"alpha_phase\":3.0,\"tau\":null,\"delay\":0.0,\"learn_tau\":false,\"learn_delay\":false,\"tau_bounds\":null,\"delay_bounds\":null,\"duration\":2.0,\"dt\":0.02,\"basis_dt\":0.01,\"relative_goal\":false,\"disable_goal\":false,\"auto_scale_basis\":false}",
    "{\"kind\":\"promp\",\"num_dof\":3,\"num_basis\":4,\"num_basis_zero_start\":2,\"num_basis_zero_goal\":1,\"basis_bandwidth_factor\":2.5,\"weight_scale\":7.0,\"tau\":1.5,\"delay\":0.1,\"learn_tau\":true,\"learn_delay\":true,\"tau_bounds\":[0.5,1.9],\"delay_bounds\":[0.0,0.4],\"duration\":1.8,\"dt\":0.01}",
    "{\"kind\":\"dmp\",\"num_dof\":2,\"num_basis\":6,\"num_basis_zero_start\":1,\"num_basis_zero_goal\":1,\"basis_bandwidth_factor\":2.0,\"weight_scale\":50.0,\"goal_scale\":0.5,\"alpha\":20.0,\"alpha_phase\":2.0,\"tau\":1.2,\"delay\":0.2,\"learn_tau\":true,\"learn_delay\":false,\"tau_bounds\":[0.4,2.0],\"delay_bounds\":[0.1,0.5],\"duration\":2.5,\"dt\":0.05}",
    "{\"kind\":\"prodmp\",\"num_dof\":7,\"num_basis\":3,\"num_basis_zero_start\":1,\"num_basis_zero_goal\":2,\"basis_bandwidth_factor\":1.5,\"weight_scale\":0.3,\"goal_scale\":2.0,\"alpha\":15.0,\"alpha_phase\":4.0,\"tau\":0.9,\"delay\":0.05,\"learn_tau\":false,\"learn_delay\":true,\"tau_bounds\":[0.2,1.0],\"delay_bounds\":[0.0,0.3],\"duration\":1.0,\"dt\":0.002,\"basis_dt\":0.004,\"relative_goal\":true,\"disable_goal\":true,\"auto_scale_basis\":true}",
];

/// TOML of the same six configurations.
const TOML: [&str; 6] = [
    "kind = \"promp\"\nnum_dof = 1\nnum_basis = 5\nnum_basis_zero_start = 1\nnum_basis_zero_goal = 0\nbasis_bandwidth_factor = 3.0\nweight_scale = 1.0\ndelay = 0.0\nlearn_tau = false\nlearn_delay = false\nduration = 2.0\ndt = 0.02\n",
    "kind = \"dmp\"\nnum_dof = 1\nnum_basis = 5\nnum_basis_zero_start = 0\nnum_basis_zero_goal = 0\nbasis_bandwidth_factor = 3.0\nweight_scale = 1.0\ngoal_scale = 1.0\nalpha = 25.0\nalpha_phase = 3.0\ndelay = 0.0\nlearn_tau = false\nlearn_delay = false\nduration = 2.0\ndt = 0.02\n",
    "kind = \"prodmp\"\nnum_dof = 1\nnum_basis = 5\nnum_basis_zero_start = 0\nnum_basis_zero_goal = 0\nbasis_bandwidth_factor = 3.0\nweight_scale = 1.0\ngoal_scale = 1.0\nalpha = 10.0\nalpha_phase = 3.0\ndelay = 0.0\nlearn_tau = false\nlearn_delay = false\nduration = 2.0\ndt = 0.02\nbasis_dt = 0.01\nrelative_goal = false\ndisable_goal = false\nauto_scale_basis = false\n",
    "kind = \"promp\"\nnum_dof = 3\nnum_basis = 4\nnum_basis_zero_start = 2\nnum_basis_zero_goal = 1\nbasis_bandwidth_factor = 2.5\nweight_scale = 7.0\ntau = 1.5\ndelay = 0.1\nlearn_tau = true\nlearn_delay = true\ntau_bounds = [0.5, 1.9]\ndelay_bounds = [0.0, 0.4]\nduration = 1.8\ndt = 0.01\n",
    "kind = \"dmp\"\nnum_dof = 2\nnum_basis = 6\nnum_basis_zero_start = 1\nnum_basis_zero_goal = 1\nbasis_bandwidth_factor = 2.0\nweight_scale = 50.0\ngoal_scale = 0.5\nalpha = 20.0\nalpha_phase = 2.0\ntau = 1.2\ndelay = 0.2\nlearn_tau = true\nlearn_delay = false\ntau_bounds = [0.4, 2.0]\ndelay_bounds = [0.1, 0.5]\nduration = 2.5\ndt = 0.05\n",
    "kind = \"prodmp\"\nnum_dof = 7\nnum_basis = 3\nnum_basis_zero_start = 1\nnum_basis_zero_goal = 2\nbasis_bandwidth_factor = 1.5\nweight_scale = 0.3\ngoal_scale = 2.0\nalpha = 15.0\nalpha_phase = 4.0\ntau = 0.9\ndelay = 0.05\nlearn_tau = false\nlearn_delay = true\ntau_bounds = [0.2, 1.0]\ndelay_bounds = [0.0, 0.3]\nduration = 1.0\ndt = 0.002\nbasis_dt = 0.004\nrelative_goal = true\ndisable_goal = true\nauto_scale_basis = true\n",
];

#[test]
fn json_and_toml_texts_are_flat_and_unchanged() {
    for (i, c) in configs().iter().enumerate() {
        let json = serde_json::to_string(c).expect("serialises");
        let toml_text = toml::to_string(c).expect("serialises");
        assert_eq!(json, JSON[i], "json {i}");
        assert_eq!(toml_text, TOML[i], "toml {i}");
        let back: MpConfig = serde_json::from_str(&json).expect("parses");
        assert_eq!(&back, c, "json round trip {i}");
        let back: MpConfig = toml::from_str(&toml_text).expect("parses");
        assert_eq!(&back, c, "toml round trip {i}");
    }
}

/// Refused inputs and the exact message each gives.
const REFUSED_JSON: [&str; 8] = [
    r#"{"kind": "promp", "weights_scale": 10.0}"#,
    r#"{"kind": "dmp", "num_basiss": 3}"#,
    r#"{"kind": "prodmp", "basis_dtt": 0.1}"#,
    r#"{"kind": "promp", "alpha": 3}"#,
    r#"{"kind": "dmp", "num_basis": -1}"#,
    r#"{"kind": "prodmp", "tau_bounds": [1.0]}"#,
    r#"{"kind": "promp", "learn_tau": 1}"#,
    r#"{"kind": "dmp", "dt": "fast"}"#,
];

const REFUSED_JSON_MESSAGES: [&str; 8] = [
    "unknown field `weights_scale`, expected one of `num_dof`, `num_basis`, `num_basis_zero_start`, `num_basis_zero_goal`, `basis_bandwidth_factor`, `weight_scale`, `tau`, `delay`, `learn_tau`, `learn_delay`, `tau_bounds`, `delay_bounds`, `duration`, `dt`",
    "unknown field `num_basiss`, expected one of `num_dof`, `num_basis`, `num_basis_zero_start`, `num_basis_zero_goal`, `basis_bandwidth_factor`, `weight_scale`, `goal_scale`, `alpha`, `alpha_phase`, `tau`, `delay`, `learn_tau`, `learn_delay`, `tau_bounds`, `delay_bounds`, `duration`, `dt`",
    "unknown field `basis_dtt`, expected one of `num_dof`, `num_basis`, `num_basis_zero_start`, `num_basis_zero_goal`, `basis_bandwidth_factor`, `weight_scale`, `goal_scale`, `alpha`, `alpha_phase`, `tau`, `delay`, `learn_tau`, `learn_delay`, `tau_bounds`, `delay_bounds`, `duration`, `dt`, `basis_dt`, `relative_goal`, `disable_goal`, `auto_scale_basis`",
    "unknown field `alpha`, expected one of `num_dof`, `num_basis`, `num_basis_zero_start`, `num_basis_zero_goal`, `basis_bandwidth_factor`, `weight_scale`, `tau`, `delay`, `learn_tau`, `learn_delay`, `tau_bounds`, `delay_bounds`, `duration`, `dt`",
    "invalid value: integer `-1`, expected usize",
    "invalid length 1, expected a tuple of size 2",
    "invalid type: integer `1`, expected a boolean",
    "invalid type: string \"fast\", expected f64",
];

const REFUSED_TOML: [&str; 5] = [
    "kind = \"promp\"\nweights_scale = 10.0\n",
    "kind = \"dmp\"\nnum_basis = -2\n",
    "kind = \"prodmp\"\ntau_bounds = [1.0]\n",
    "kind = \"promp\"\nnum_dof = \"seven\"\n",
    "kind = \"prodmp\"\nalpha_phasee = 3.0\n",
];

const REFUSED_TOML_MESSAGES: [&str; 5] = [
    "unknown field `weights_scale`, expected one of `num_dof`, `num_basis`, `num_basis_zero_start`, `num_basis_zero_goal`, `basis_bandwidth_factor`, `weight_scale`, `tau`, `delay`, `learn_tau`, `learn_delay`, `tau_bounds`, `delay_bounds`, `duration`, `dt`\n",
    "invalid value: integer `-2`, expected usize\n",
    "invalid length 1, expected a tuple of size 2\n",
    "invalid type: string \"seven\", expected usize\n",
    "unknown field `alpha_phasee`, expected one of `num_dof`, `num_basis`, `num_basis_zero_start`, `num_basis_zero_goal`, `basis_bandwidth_factor`, `weight_scale`, `goal_scale`, `alpha`, `alpha_phase`, `tau`, `delay`, `learn_tau`, `learn_delay`, `tau_bounds`, `delay_bounds`, `duration`, `dt`, `basis_dt`, `relative_goal`, `disable_goal`, `auto_scale_basis`\n",
];

/// Each configuration read on its own (not through the `kind` tag), where the TOML
/// message names the key and its line.
fn direct(i: usize, text: &str) -> String {
    use movprim::{DmpConfig, ProDmpConfig, ProMpConfig};
    let err = match i % 3 {
        0 => toml::from_str::<ProMpConfig>(text).map(|_| ()),
        1 => toml::from_str::<DmpConfig>(text).map(|_| ()),
        _ => toml::from_str::<ProDmpConfig>(text).map(|_| ()),
    };
    err.unwrap_err().to_string()
}

const REFUSED_DIRECT: [&str; 6] = [
    "num_basis = -2\n",
    "num_dof = 2\nweights_scale = 3.0\n",
    "basis_dt = \"x\"\n",
    "tau_bounds = [1.0]\n",
    "alpha = true\n",
    "learn_delay = 1\n",
];

const REFUSED_DIRECT_MESSAGES: [&str; 6] = [
    "TOML parse error at line 1, column 13\n  |\n1 | num_basis = -2\n  |             ^^\ninvalid value: integer `-2`, expected usize\n",
    "TOML parse error at line 2, column 1\n  |\n2 | weights_scale = 3.0\n  | ^^^^^^^^^^^^^\nunknown field `weights_scale`, expected one of `num_dof`, `num_basis`, `num_basis_zero_start`, `num_basis_zero_goal`, `basis_bandwidth_factor`, `weight_scale`, `goal_scale`, `alpha`, `alpha_phase`, `tau`, `delay`, `learn_tau`, `learn_delay`, `tau_bounds`, `delay_bounds`, `duration`, `dt`\n",
    "TOML parse error at line 1, column 12\n  |\n1 | basis_dt = \"x\"\n  |            ^^^\ninvalid type: string \"x\", expected f64\n",
    "TOML parse error at line 1, column 14\n  |\n1 | tau_bounds = [1.0]\n  |              ^^^^^\ninvalid length 1, expected a tuple of size 2\n",
    "TOML parse error at line 1, column 9\n  |\n1 | alpha = true\n  |         ^^^^\ninvalid type: boolean `true`, expected f64\n",
    "TOML parse error at line 1, column 15\n  |\n1 | learn_delay = 1\n  |               ^\ninvalid type: integer `1`, expected a boolean\n",
];

const NOT_A_TABLE_MESSAGES: [&str; 3] = [
    "invalid type: integer `3`, expected struct ProMpConfig at line 1 column 1",
    "invalid type: boolean `true`, expected struct DmpConfig at line 1 column 4",
    "invalid type: string \"prodmp\", expected struct ProDmpConfig at line 1 column 8",
];

#[test]
fn refused_inputs_keep_their_messages() {
    for (i, text) in REFUSED_DIRECT.iter().enumerate() {
        let err = direct(i, text);
        assert_eq!(err, REFUSED_DIRECT_MESSAGES[i], "direct {i}");
    }
    let not_a_table = [
        serde_json::from_str::<movprim::ProMpConfig>("3").map(|_| ()),
        serde_json::from_str::<movprim::DmpConfig>("true").map(|_| ()),
        serde_json::from_str::<movprim::ProDmpConfig>("\"prodmp\"").map(|_| ()),
    ];
    for (i, r) in not_a_table.into_iter().enumerate() {
        let err = r.unwrap_err().to_string();
        assert_eq!(err, NOT_A_TABLE_MESSAGES[i], "not a table {i}");
    }
    for (i, text) in REFUSED_JSON.iter().enumerate() {
        let err = serde_json::from_str::<MpConfig>(text)
            .unwrap_err()
            .to_string();
        assert_eq!(err, REFUSED_JSON_MESSAGES[i], "json {i}");
    }
    for (i, text) in REFUSED_TOML.iter().enumerate() {
        let err = toml::from_str::<MpConfig>(text).unwrap_err().to_string();
        assert_eq!(err, REFUSED_TOML_MESSAGES[i], "toml {i}");
    }
}
