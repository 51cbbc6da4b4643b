//! ProDMP: exact initial conditions, rest state, agreement with the integrated DMP,
//! goal options, auto-scaling, velocities, the range beyond the pre-computed grid and
//! the evaluation paths.

mod common;

use common::{build, eval, grid, max_abs_diff, random_params, rk4_positions, rng, uniform};
use movprim::{DmpConfig, MpCommon, MpError, ProDmpConfig};

/// Agreement of two evaluations of the same closed form (rounding only).
const EXACT_TOL: f64 = 1e-11;
/// The reference's bound on the ProDMP/DMP discrepancy (MP_PyTorch's test).
const DMP_MATCH_TOL: f64 = 4.1e-3;

fn config() -> ProDmpConfig {
    ProDmpConfig {
        common: MpCommon {
            num_dof: 2,
            num_basis: 5,
            weight_scale: 10.0,
            duration: 2.0,
            dt: 0.01,
            ..MpCommon::prodmp()
        },
        ..Default::default()
    }
}

/// Position and velocity at `init_time` equal the initial state, for starts at 0 and
/// later (replanning), fixed and learned τ/delay, with random weights and goals.
#[test]
fn initial_conditions_are_matched_exactly() {
    let mut r = rng(21);
    let mut worst: f64 = 0.0;
    for learn in [false, true] {
        let mp = build(ProDmpConfig {
            common: MpCommon {
                learn_tau: learn,
                learn_delay: learn,
                num_basis_zero_start: 1,
                ..config().common
            },
            alpha: 25.0,
            ..config()
        });
        for init_time in [0.0, 0.37, 1.2] {
            for _ in 0..5 {
                let mut params = random_params(&mp, &mut r, 5.0);
                if learn {
                    params[1] = params[1].min(init_time);
                }
                let y0 = uniform(&mut r, 2, -1.0, 1.0);
                let v0 = uniform(&mut r, 2, -1.0, 1.0);
                let (pos, vel) = eval(&mp, &params, init_time, &y0, &v0, &[init_time]);
                worst = worst
                    .max(max_abs_diff(&pos, &y0))
                    .max(max_abs_diff(&vel, &v0));
            }
        }
    }
    assert!(
        worst < EXACT_TOL,
        "largest initial-condition error: {worst}"
    );
}

/// Zero weights, the goal at y₀ and no initial velocity: the rest state.
#[test]
fn rest_state_is_kept() {
    let mp = build(config());
    let y0 = [0.4, -1.2];
    let wpd = mp.weights_per_dof();
    let mut params = vec![0.0; mp.num_params()];
    params[wpd - 1] = y0[0];
    params[2 * wpd - 1] = y0[1];
    let (pos, vel) = eval(&mp, &params, 0.0, &y0, &[0.0; 2], mp.default_times());
    let expected: Vec<f64> = (0..mp.num_times()).flat_map(|_| y0).collect();
    let err = max_abs_diff(&pos, &expected);
    let vmax = vel.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        err < EXACT_TOL && vmax < EXACT_TOL,
        "position error {err}, velocity {vmax}"
    );
}

/// The setting of MP_PyTorch's DMP-vs-ProDMP test: τ = 3 s, 9 basis, bandwidth 2,
/// α = 25, α_z = 2, large weights, y₀ = 5, evaluated over 5 s.
fn dmp_setting(dt: f64) -> DmpConfig {
    DmpConfig {
        common: MpCommon {
            num_dof: 2,
            num_basis: 9,
            basis_bandwidth_factor: 2.0,
            tau: Some(3.0),
            duration: 5.0,
            dt,
            ..MpCommon::dmp()
        },
        alpha: 25.0,
        alpha_phase: 2.0,
        ..Default::default()
    }
}

fn prodmp_setting(dt: f64, basis_dt: f64) -> ProDmpConfig {
    let d = dmp_setting(dt);
    ProDmpConfig {
        common: MpCommon {
            num_dof: d.common.num_dof,
            num_basis: d.common.num_basis,
            basis_bandwidth_factor: d.common.basis_bandwidth_factor,
            tau: d.common.tau,
            duration: d.common.duration,
            dt,
            ..MpCommon::prodmp()
        },
        alpha: d.alpha,
        alpha_phase: d.alpha_phase,
        basis_dt,
        ..Default::default()
    }
}

const DMP_WEIGHTS: [f64; 10] = [
    100.0, 200.0, 300.0, -100.0, -200.0, -300.0, 100.0, 200.0, 300.0, -2.0,
];

/// Positions of the DMP and the ProDMP of the reference setting from t = 0 (reported)
/// to 5 s.
fn dmp_and_prodmp(dt: f64, basis_dt: f64) -> (Vec<f64>, Vec<f64>) {
    let dmp = build(dmp_setting(dt));
    let prodmp = build(prodmp_setting(dt, basis_dt));
    let params: Vec<f64> = DMP_WEIGHTS
        .iter()
        .chain(DMP_WEIGHTS.iter())
        .copied()
        .collect();
    let mut times = vec![0.0];
    times.extend_from_slice(dmp.default_times());
    let y0 = [5.0, 5.0];
    let (pd, _) = eval(&dmp, &params, 0.0, &y0, &[0.0; 2], &times);
    let (pp, _) = eval(&prodmp, &params, 0.0, &y0, &[0.0; 2], &times);
    (pd, pp)
}

/// ProDMP with the same weights matches the numerically integrated DMP. On the reference's
/// own grid (6000 steps over 5 s, basis_dt 1 ms) its criterion max(DMP − ProDMP) < 4.1e-3
/// holds; the absolute error is 6.7e-3 there, below 4.1e-3 from dt = 0.5 ms on, and it
/// halves with dt (the Euler error of the DMP dominates).
#[test]
fn matches_the_integrated_dmp() {
    let (pd, pp) = dmp_and_prodmp(5.0 / 6000.0, 0.001);
    let signed = pd
        .iter()
        .zip(&pp)
        .map(|(a, b)| a - b)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        signed < DMP_MATCH_TOL,
        "reference criterion: max(DMP − ProDMP) = {signed}"
    );
    let errors: Vec<f64> = [0.001, 0.0005, 0.00025]
        .iter()
        .map(|&dt| {
            let (pd, pp) = dmp_and_prodmp(dt, dt);
            max_abs_diff(&pd, &pp)
        })
        .collect();
    assert!(
        errors[1] < DMP_MATCH_TOL,
        "absolute errors per dt: {errors:?}"
    );
    for e in errors.windows(2) {
        let ratio = e[0] / e[1];
        assert!(
            (1.8..2.2).contains(&ratio),
            "errors should halve with dt: {errors:?}"
        );
    }
}

/// The closed form itself is accurate: against a fine RK4 integration of the same ODE
/// the ProDMP error is second order in basis_dt (the trapezoid rule), far below the
/// Euler DMP's.
#[test]
fn closed_form_matches_rk4() {
    let c = dmp_setting(0.001);
    let s_check: Vec<f64> = (1..=10).map(|i| i as f64 / 6.0).collect();
    let times: Vec<f64> = s_check.iter().map(|s| s * 3.0).collect();
    let reference = rk4_positions(&c, &DMP_WEIGHTS[..9], DMP_WEIGHTS[9], 5.0, &s_check);
    let params: Vec<f64> = DMP_WEIGHTS
        .iter()
        .chain(DMP_WEIGHTS.iter())
        .copied()
        .collect();
    let mut errors = Vec::new();
    for basis_dt in [0.004, 0.002, 0.001] {
        let prodmp = build(prodmp_setting(0.001, basis_dt));
        let (pos, _) = eval(&prodmp, &params, 0.0, &[5.0, 5.0], &[0.0; 2], &times);
        let first: Vec<f64> = pos.iter().step_by(2).copied().collect();
        errors.push(max_abs_diff(&first, &reference));
    }
    assert!(errors[2] < 1e-4, "errors per basis_dt: {errors:?}");
    for e in errors.windows(2) {
        let ratio = e[0] / e[1];
        assert!(
            (3.0..5.0).contains(&ratio),
            "errors should quarter with basis_dt: {errors:?}"
        );
    }
}

/// A relative goal g is the absolute goal g + y₀; a disabled relative goal is the absolute
/// goal y₀ (MP_PyTorch's relative-goal test).
#[test]
fn relative_and_disabled_goal() {
    let mut r = rng(22);
    let absolute = build(ProDmpConfig {
        common: MpCommon {
            learn_tau: true,
            learn_delay: true,
            ..config().common
        },
        ..config()
    });
    let relative = build(ProDmpConfig {
        common: MpCommon {
            learn_tau: true,
            learn_delay: true,
            ..config().common
        },
        relative_goal: true,
        ..config()
    });
    let disabled = build(ProDmpConfig {
        common: MpCommon {
            learn_tau: true,
            learn_delay: true,
            ..config().common
        },
        relative_goal: true,
        disable_goal: true,
        ..config()
    });
    let y0 = [1.0, -0.5];
    let mut abs_params = random_params(&absolute, &mut r, 3.0);
    abs_params[1] = 0.0;
    let wpd = absolute.weights_per_dof();
    abs_params[2 + wpd - 1] = y0[0];
    abs_params[2 + 2 * wpd - 1] = y0[1];
    let mut rel_params = abs_params.clone();
    rel_params[2 + wpd - 1] = 0.0;
    rel_params[2 + 2 * wpd - 1] = 0.0;
    let dis_params: Vec<f64> = abs_params[..2]
        .iter()
        .chain(&abs_params[2..2 + wpd - 1])
        .chain(&abs_params[2 + wpd..2 + 2 * wpd - 1])
        .copied()
        .collect();
    assert_eq!(dis_params.len(), disabled.num_params());
    let times = absolute.default_times();
    let v0 = [0.3, 0.1];
    let a = eval(&absolute, &abs_params, 0.0, &y0, &v0, times);
    let b = eval(&relative, &rel_params, 0.0, &y0, &v0, times);
    let c = eval(&disabled, &dis_params, 0.0, &y0, &v0, times);
    let err = max_abs_diff(&a.0, &b.0)
        .max(max_abs_diff(&a.1, &b.1))
        .max(max_abs_diff(&a.0, &c.0))
        .max(max_abs_diff(&a.1, &c.1));
    assert!(err < EXACT_TOL, "largest disagreement: {err}");
}

/// With auto-scaling, each weight basis (and the goal basis) peaks at exactly 1 on the
/// pre-computation grid: a unit weight from rest at 0 traces s_w · B_k.
#[test]
fn auto_scaled_basis_peaks_at_one() {
    let c = ProDmpConfig {
        common: MpCommon {
            num_dof: 1,
            weight_scale: 1.0,
            ..config().common
        },
        goal_scale: 1.0,
        auto_scale_basis: true,
        ..config()
    };
    let mp = build(c.clone());
    let tau = c.common.duration;
    // Grid points s_j = j basis_dt / τ for s ≤ 6, i.e. t = j basis_dt up to 6 τ.
    let times = grid(0.0, 6.0 * tau, (6.0 * tau / c.basis_dt).round() as usize);
    let mut worst: f64 = 0.0;
    for k in 0..mp.num_params() {
        let mut params = vec![0.0; mp.num_params()];
        params[k] = 1.0;
        let (pos, _) = eval(&mp, &params, 0.0, &[0.0], &[0.0], &times);
        let peak = pos.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
        worst = worst.max((peak - 1.0).abs());
    }
    assert!(
        worst < EXACT_TOL,
        "largest deviation of a peak from 1: {worst}"
    );
}

/// Velocities agree with central differences of the positions on the basis grid
/// (to the O(Δ) accuracy of the interpolated tables).
#[test]
fn velocities_match_finite_differences() {
    let mut r = rng(23);
    let mp = build(ProDmpConfig {
        common: MpCommon {
            dt: 0.01,
            ..config().common
        },
        basis_dt: 0.01,
        ..config()
    });
    let params = random_params(&mp, &mut r, 5.0);
    let y0 = uniform(&mut r, 2, -1.0, 1.0);
    let v0 = uniform(&mut r, 2, -1.0, 1.0);
    let times = mp.default_times().to_vec();
    let (pos, vel) = eval(&mp, &params, 0.0, &y0, &v0, &times);
    let d = 2;
    let (mut worst, mut vmax): (f64, f64) = (0.0, 0.0);
    for t in 1..times.len() - 1 {
        for j in 0..d {
            let fd = (pos[(t + 1) * d + j] - pos[(t - 1) * d + j]) / (times[t + 1] - times[t - 1]);
            worst = worst.max((fd - vel[t * d + j]).abs());
            vmax = vmax.max(vel[t * d + j].abs());
        }
    }
    assert!(
        worst < 2e-3 * vmax,
        "largest deviation {worst} for velocities up to {vmax}"
    );
}

/// Far beyond the pre-computed range (τ = 2 dt, s up to 50) the trajectory stays finite
/// and rests at the goal.
#[test]
fn beyond_the_precomputed_range() {
    let mut r = rng(24);
    let mp = build(ProDmpConfig {
        common: MpCommon {
            learn_tau: true,
            ..config().common
        },
        ..config()
    });
    let mut params = random_params(&mp, &mut r, 5.0);
    params[0] = 2.0 * mp.dt();
    let wpd = mp.weights_per_dof();
    let goals = [params[wpd], params[2 * wpd]];
    let (pos, vel) = eval(&mp, &params, 0.0, &[0.0; 2], &[0.0; 2], mp.default_times());
    assert!(pos.iter().chain(&vel).all(|v| v.is_finite()));
    let last = &pos[pos.len() - 2..];
    assert!(
        max_abs_diff(last, &goals) < 1e-6,
        "final {last:?} vs goals {goals:?}"
    );
}

/// Cached grid, chunked rows (one time at a time), batches and learned phase agree.
#[test]
fn evaluation_paths_agree() {
    let mut r = rng(25);
    for num_dof in [1, 7, 11] {
        for learn in [false, true] {
            let mp = build(ProDmpConfig {
                common: MpCommon {
                    num_dof,
                    learn_tau: learn,
                    learn_delay: learn,
                    ..config().common
                },
                ..config()
            });
            let batch = 4;
            let (d, np) = (num_dof, mp.num_params());
            let mut params: Vec<f64> = (0..batch)
                .flat_map(|_| random_params(&mp, &mut r, 2.0))
                .collect();
            if learn {
                for b in 0..batch {
                    params[b * np + 1] = 0.0;
                }
            }
            let y0 = uniform(&mut r, batch * d, -1.0, 1.0);
            let v0 = uniform(&mut r, batch * d, -1.0, 1.0);
            let times = mp.default_times().to_vec();
            let n = times.len() * d;
            let (mut pos, mut vel) = (vec![0.0; batch * n], vec![0.0; batch * n]);
            mp.trajectories_into(&params, 0.0, &y0, &v0, &times, &mut pos, &mut vel)
                .expect("valid batch");
            let mut worst: f64 = 0.0;
            for b in 0..batch {
                let p = &params[b * np..(b + 1) * np];
                let (y, v) = (&y0[b * d..(b + 1) * d], &v0[b * d..(b + 1) * d]);
                for (i, &t) in times.iter().enumerate() {
                    let (tp, tv) = eval(&mp, p, 0.0, y, v, &[t]);
                    worst = worst.max(max_abs_diff(&tp, &pos[b * n + i * d..b * n + (i + 1) * d]));
                    worst = worst.max(max_abs_diff(&tv, &vel[b * n + i * d..b * n + (i + 1) * d]));
                }
            }
            assert!(
                worst < EXACT_TOL,
                "largest disagreement ({num_dof} DoF, learned {learn}): {worst}"
            );
        }
    }
}

/// A stiffness that would overflow the pre-computed integrals, and a too fine grid, are
/// typed errors.
#[test]
fn precomputation_limits_are_errors() {
    let err = ProDmpConfig {
        alpha: 500.0,
        ..config()
    };
    assert!(matches!(
        movprim::MpConfig::Prodmp(err).build().unwrap_err(),
        MpError::AlphaTooLarge { .. }
    ));
    let fine = ProDmpConfig {
        basis_dt: 1e-7,
        ..config()
    };
    let e = movprim::MpConfig::Prodmp(fine).build().unwrap_err();
    assert!(matches!(e, MpError::GridTooLarge { .. }), "{e}");
    assert_eq!(e.field(), Some("basis_dt"));
}

/// Regression: a start long after the movement began (s₀ = 250 with a short learned τ)
/// made det = y₁(s₀)² underflow to 0 and every output NaN; the initial-value terms are now
/// evaluated in closed form relative to s₀, so the start state is still matched.
#[test]
fn late_start_keeps_the_initial_conditions() {
    let mp = build(ProDmpConfig {
        common: MpCommon {
            learn_tau: true,
            ..config().common
        },
        ..config()
    });
    let mut params = vec![0.3; mp.num_params()];
    params[0] = 0.04;
    let init_time = 10.0;
    let (y0, v0) = ([0.5, -0.5], [0.2, 0.1]);
    let times: Vec<f64> = std::iter::once(init_time)
        .chain(mp.default_times().iter().map(|t| t + init_time))
        .collect();
    let (pos, vel) = eval(&mp, &params, init_time, &y0, &v0, &times);
    assert!(
        pos.iter().chain(&vel).all(|v| v.is_finite()),
        "outputs must be finite"
    );
    let err = max_abs_diff(&pos[..2], &y0).max(max_abs_diff(&vel[..2], &v0));
    assert!(err < EXACT_TOL, "initial-condition error {err}");
}
