//! Configuration: documented defaults, serde (tagging, defaults, unknown fields), typed
//! errors for invalid configurations and for malformed call arguments.

mod common;

use common::build;
use movprim::{DmpConfig, MpCommon, MpConfig, MpError, ProDmpConfig, ProMpConfig};

/// The defaults the docs promise (and the spec fixes).
#[test]
fn documented_defaults() {
    let p = ProMpConfig::default();
    assert_eq!(
        (
            p.common.num_basis,
            p.common.num_basis_zero_start,
            p.common.num_basis_zero_goal
        ),
        (5, 1, 0)
    );
    assert_eq!(
        (p.common.basis_bandwidth_factor, p.common.weight_scale),
        (3.0, 1.0)
    );
    assert_eq!(
        (
            p.common.tau,
            p.common.delay,
            p.common.learn_tau,
            p.common.learn_delay
        ),
        (None, 0.0, false, false)
    );
    let d = DmpConfig::default();
    assert_eq!((d.alpha, d.alpha_phase, d.goal_scale), (25.0, 3.0, 1.0));
    assert_eq!(d.common.num_basis_zero_start, 0);
    let r = ProDmpConfig::default();
    assert_eq!((r.alpha, r.alpha_phase, r.basis_dt), (10.0, 3.0, 0.01));
    assert!(!r.relative_goal && !r.disable_goal && !r.auto_scale_basis);
    // τ defaults to the duration.
    let mp = build(ProMpConfig {
        common: MpCommon {
            duration: 1.7,
            ..MpCommon::promp()
        },
    });
    assert_eq!(mp.tau(&[]), 1.7);
    assert_eq!(mp.num_times(), 85);
    assert_eq!(mp.default_times().last(), Some(&1.7));
}

/// Configs are tagged by `kind`, missing fields take the defaults, and unknown fields are
/// rejected with their name.
#[test]
fn serde_tagging_defaults_and_unknown_fields() {
    let c: MpConfig =
        serde_json::from_str(r#"{"kind": "promp", "num_dof": 7, "basis_bandwidth_factor": 2}"#)
            .expect("valid config");
    assert_eq!(
        c,
        MpConfig::Promp(ProMpConfig {
            common: MpCommon {
                num_dof: 7,
                basis_bandwidth_factor: 2.0,
                ..MpCommon::promp()
            }
        })
    );
    let c: MpConfig = serde_json::from_str(
        r#"{"kind": "prodmp", "learn_tau": true, "tau_bounds": [0.8, 1.5], "relative_goal": true}"#,
    )
    .expect("valid config");
    let MpConfig::Prodmp(p) = &c else {
        panic!("wrong kind: {c:?}");
    };
    assert_eq!(p.common.tau_bounds, Some((0.8, 1.5)));
    let round: MpConfig =
        serde_json::from_str(&serde_json::to_string(&c).expect("serialises")).expect("parses");
    assert_eq!(round, c);
    // TOML, as the task configs spell it: tuples are arrays.
    let t: MpConfig = toml::from_str(
        "kind = \"promp\"\nnum_dof = 7\nlearn_tau = true\ntau_bounds = [0.8, 1.5]\n",
    )
    .expect("valid TOML config");
    assert_eq!(t.num_dof(), 7);
    let MpConfig::Promp(p) = t else {
        panic!("wrong kind");
    };
    assert_eq!(p.common.tau_bounds, Some((0.8, 1.5)));
    let err =
        serde_json::from_str::<MpConfig>(r#"{"kind": "promp", "num_basiss": 3}"#).unwrap_err();
    assert!(err.to_string().contains("num_basiss"), "{err}");
    let err = serde_json::from_str::<MpConfig>(r#"{"kind": "promp", "alpha": 3}"#).unwrap_err();
    assert!(err.to_string().contains("alpha"), "{err}");
    let err = serde_json::from_str::<MpConfig>(r#"{"kind": "spline"}"#).unwrap_err();
    assert!(err.to_string().contains("spline"), "{err}");
}

fn build_err(c: impl Into<MpConfig>) -> MpError {
    c.into().build().expect_err("invalid configuration")
}

/// Invalid configurations are typed errors that name their field.
#[test]
fn invalid_configurations() {
    let e = build_err(ProMpConfig {
        common: MpCommon {
            num_basis: 0,
            ..MpCommon::promp()
        },
    });
    assert_eq!(e, MpError::ZeroCount { name: "num_basis" });
    let e = build_err(ProMpConfig {
        common: MpCommon {
            num_dof: 0,
            ..MpCommon::promp()
        },
    });
    assert_eq!(e.field(), Some("num_dof"));
    for tau in [0.0, -1.0, f64::NAN] {
        let e = build_err(ProMpConfig {
            common: MpCommon {
                tau: Some(tau),
                ..MpCommon::promp()
            },
        });
        assert!(matches!(e, MpError::NonPositive { name: "tau", .. }), "{e}");
    }
    let e = build_err(DmpConfig {
        alpha: 0.0,
        ..Default::default()
    });
    assert_eq!(e.field(), Some("alpha"));
    let e = build_err(ProMpConfig {
        common: MpCommon {
            delay: -0.1,
            ..MpCommon::promp()
        },
    });
    assert_eq!(e.field(), Some("delay"));
    let e = build_err(ProMpConfig {
        common: MpCommon {
            dt: 5.0,
            duration: 1.0,
            ..MpCommon::promp()
        },
    });
    assert!(matches!(e, MpError::NoTimeSteps { .. }), "{e}");
    let e = build_err(ProMpConfig {
        common: MpCommon {
            learn_tau: true,
            tau_bounds: Some((1.5, 0.8)),
            ..MpCommon::promp()
        },
    });
    assert!(
        matches!(
            e,
            MpError::InvalidBounds {
                name: "tau_bounds",
                ..
            }
        ),
        "{e}"
    );
    let e = build_err(ProMpConfig {
        common: MpCommon {
            learn_tau: true,
            tau_bounds: Some((0.0, 0.8)),
            ..MpCommon::promp()
        },
    });
    assert!(matches!(e, MpError::InvalidBounds { .. }), "{e}");
    let e = build_err(ProMpConfig {
        common: MpCommon {
            learn_delay: true,
            delay_bounds: Some((-0.1, 0.8)),
            ..MpCommon::promp()
        },
    });
    assert!(
        matches!(
            e,
            MpError::InvalidBounds {
                name: "delay_bounds",
                ..
            }
        ),
        "{e}"
    );
    let e = build_err(ProMpConfig {
        common: MpCommon {
            num_basis: 60,
            num_basis_zero_start: 5,
            ..MpCommon::promp()
        },
    });
    assert_eq!(e, MpError::TooManyBasisFunctions { total: 65, max: 64 });
    let e = build_err(ProMpConfig {
        common: MpCommon {
            basis_bandwidth_factor: 0.0,
            ..MpCommon::promp()
        },
    });
    assert_eq!(e.field(), Some("basis_bandwidth_factor"));
}

/// Wrong argument lengths and non-finite inputs are typed errors, and leave the outputs
/// untouched.
#[test]
fn malformed_arguments() {
    let mp = build(ProMpConfig {
        common: MpCommon {
            num_dof: 2,
            ..MpCommon::promp()
        },
    });
    let np = mp.num_params();
    let nt = mp.num_times();
    let times = mp.default_times().to_vec();
    let (mut pos, mut vel) = (vec![7.0; 2 * nt * 2], vec![7.0; 2 * nt * 2]);
    let e = mp
        .trajectory_into(
            &vec![0.0; np + 1],
            0.0,
            &[0.0; 2],
            &[0.0; 2],
            &times,
            &mut pos[..nt * 2],
            &mut vel[..nt * 2],
        )
        .unwrap_err();
    assert_eq!(
        e,
        MpError::LengthMismatch {
            name: "params",
            expected: np,
            actual: np + 1
        }
    );
    let e = mp
        .trajectories_into(
            &vec![0.0; np + 1],
            0.0,
            &[0.0; 2],
            &[0.0; 2],
            &times,
            &mut pos,
            &mut vel,
        )
        .unwrap_err();
    assert!(
        matches!(e, MpError::NotWholeRows { name: "params", .. }),
        "{e}"
    );
    let e = mp
        .trajectories_into(
            &vec![0.0; 2 * np],
            0.0,
            &[0.0; 2],
            &[0.0; 4],
            &times,
            &mut pos,
            &mut vel,
        )
        .unwrap_err();
    assert_eq!(e.field(), Some("init_pos"));
    let e = mp
        .trajectories_into(
            &vec![0.0; 2 * np],
            0.0,
            &[0.0; 4],
            &[0.0; 4],
            &times,
            &mut pos[1..],
            &mut vel,
        )
        .unwrap_err();
    assert_eq!(e.field(), Some("pos_out"));
    let mut bad = vec![0.0; 2 * np];
    bad[np + 3] = f64::NAN;
    let e = mp
        .trajectories_into(&bad, 0.0, &[0.0; 4], &[0.0; 4], &times, &mut pos, &mut vel)
        .unwrap_err();
    assert!(
        matches!(e, MpError::NonFiniteInput { name: "params", index, .. } if index == np + 3),
        "{e}"
    );
    let e = mp
        .trajectories_into(
            &vec![0.0; 2 * np],
            f64::INFINITY,
            &[0.0; 4],
            &[0.0; 4],
            &times,
            &mut pos,
            &mut vel,
        )
        .unwrap_err();
    assert_eq!(e.field(), Some("init_time"));
    assert!(
        pos.iter().chain(&vel).all(|v| *v == 7.0),
        "outputs untouched on error"
    );
    // An empty batch is fine and writes nothing.
    mp.trajectories_into(&[], 0.0, &[], &[], &times, &mut [], &mut [])
        .expect("empty batch");
    let mut out = vec![0.0; np];
    assert_eq!(
        mp.clip_params(&[0.0; 3], &mut out).unwrap_err().field(),
        Some("params")
    );
}

/// `with_weight_scale` changes only the scale: for a ProMP, weights `w` under scale `s`
/// give the trajectory of weights `s·w` under scale 1; every generator reads it back.
#[test]
fn with_weight_scale_scales_the_weights() {
    const TOL: f64 = 1e-12;
    let base: MpConfig = ProMpConfig {
        common: MpCommon {
            num_dof: 2,
            ..MpCommon::promp()
        },
    }
    .into();
    let scale = 7.5;
    let scaled = base.clone().with_weight_scale(scale);
    assert_eq!(scaled.weight_scale(), scale);
    let (one, many) = (base.build().unwrap(), scaled.build().unwrap());
    let mut r = common::rng(3);
    let w = common::random_params(&one, &mut r, 1.0);
    let sw: Vec<f64> = w.iter().map(|x| scale * x).collect();
    let (y0, v0) = ([0.3, -0.2], [0.0, 0.0]);
    let a = many.trajectory(&w, 0.0, &y0, &v0).unwrap();
    let b = one.trajectory(&sw, 0.0, &y0, &v0).unwrap();
    let err = common::max_abs_diff(&a.pos, &b.pos).max(common::max_abs_diff(&a.vel, &b.vel));
    assert!(err < TOL, "largest difference {err}");
    let c = one.trajectory(&w, 0.0, &y0, &v0).unwrap();
    assert!(
        common::max_abs_diff(&a.pos, &c.pos) > 1e-3,
        "the scale had no effect"
    );
    for c in [
        MpConfig::from(DmpConfig::default()),
        MpConfig::from(ProDmpConfig::default()),
    ] {
        assert_eq!(c.with_weight_scale(0.25).weight_scale(), 0.25);
    }
}

/// The weight scale is spelt `weight_scale`; a file that still writes the former
/// `weights_scale` is refused with an error naming that key, for every generator and in
/// both TOML and JSON.
#[test]
fn the_former_weight_scale_key_is_refused_by_name() {
    for kind in ["promp", "dmp", "prodmp"] {
        let json = format!(r#"{{"kind": "{kind}", "weights_scale": 10.0}}"#);
        let err = serde_json::from_str::<MpConfig>(&json).unwrap_err();
        assert!(err.to_string().contains("weights_scale"), "{kind}: {err}");
        let toml_text = format!("kind = \"{kind}\"\nweights_scale = 10.0\n");
        let err = toml::from_str::<MpConfig>(&toml_text).unwrap_err();
        assert!(err.to_string().contains("weights_scale"), "{kind}: {err}");
        let good: MpConfig = toml::from_str(&format!("kind = \"{kind}\"\nweight_scale = 10.0\n"))
            .expect("the current key parses");
        assert_eq!(good.weight_scale(), 10.0);
    }
}
