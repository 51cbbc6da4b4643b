//! ProMP: parameter layout, closed-form checks, velocities, delay and duration handling,
//! and agreement of every evaluation path (cached grid, chunked rows, batches, many DoF).

mod common;

use common::{build, eval, grid, max_abs_diff, random_params, rng, uniform};
use movprim::basis::NormalizedRbf;
use movprim::{DmpConfig, MovementPrimitive, MpCommon, ProDmpConfig, ProMpConfig, phase};
use proptest::prelude::*;
use proptest::test_runner::{Config as PropConfig, RngAlgorithm, TestRng, TestRunner};
use rand::RngExt;

/// Agreement of two evaluations of the same closed form (rounding only).
const EXACT_TOL: f64 = 1e-12;

/// Reference ProMP written directly from the formula with the public phase and basis.
fn promp_direct(c: &ProMpConfig, params: &[f64], y0: &[f64], times: &[f64]) -> Vec<f64> {
    let total = c.common.num_basis + c.common.num_basis_zero_start + c.common.num_basis_zero_goal;
    let basis = NormalizedRbf::linear(total, c.common.basis_bandwidth_factor);
    let mut i = 0;
    let mut tau = c.common.tau.unwrap_or(c.common.duration);
    let mut delay = c.common.delay;
    if c.common.learn_tau {
        let (lo, hi) = c
            .common
            .tau_bounds
            .unwrap_or((2.0 * c.common.dt, c.common.duration));
        tau = params[0].clamp(lo, hi);
        i += 1;
    }
    if c.common.learn_delay {
        let (lo, hi) = c
            .common
            .delay_bounds
            .unwrap_or((0.0, c.common.duration - 2.0 * c.common.dt));
        delay = params[i].clamp(lo, hi);
        i += 1;
    }
    let w = &params[i..];
    let mut phi = vec![0.0; total];
    let mut out = Vec::new();
    for &t in times {
        let (z, _) = phase::linear(t, tau, delay);
        basis.eval(z, &mut phi);
        for d in 0..c.common.num_dof {
            let mut y = if c.common.num_basis_zero_start > 0 {
                y0[d]
            } else {
                0.0
            };
            for k in 0..c.common.num_basis {
                y += phi[c.common.num_basis_zero_start + k]
                    * c.common.weight_scale
                    * w[d * c.common.num_basis + k];
            }
            out.push(y);
        }
    }
    out
}

/// Parameter counts of the paper's black-box configurations.
#[test]
fn paper_parameter_counts() {
    let box_pushing = build(ProMpConfig {
        common: MpCommon {
            num_dof: 7,
            basis_bandwidth_factor: 2.0,
            ..MpCommon::promp()
        },
    });
    assert_eq!(box_pushing.num_params(), 35);
    let hopper = build(ProMpConfig {
        common: MpCommon {
            num_dof: 3,
            ..MpCommon::promp()
        },
    });
    assert_eq!(hopper.num_params(), 15);
    // Beer pong: 2 + 2 zero-start per joint; the release time is added by the task.
    let beer_pong = build(ProMpConfig {
        common: MpCommon {
            num_dof: 7,
            num_basis: 2,
            num_basis_zero_start: 2,
            ..MpCommon::promp()
        },
    });
    assert_eq!(beer_pong.num_params(), 14);
    let table_tennis = build(ProMpConfig {
        common: MpCommon {
            num_dof: 7,
            num_basis: 3,
            num_basis_zero_start: 1,
            num_basis_zero_goal: 1,
            learn_tau: true,
            learn_delay: true,
            tau_bounds: Some((0.8, 1.5)),
            delay_bounds: Some((0.05, 0.15)),
            ..MpCommon::promp()
        },
    });
    assert_eq!(table_tennis.num_params(), 23);
    let (lo, hi) = table_tennis.param_bounds();
    assert_eq!((lo[0], hi[0], lo[1], hi[1]), (0.8, 1.5, 0.05, 0.15));
    assert!(lo[2..].iter().all(|v| *v == f64::NEG_INFINITY));
    assert!(hi[2..].iter().all(|v| *v == f64::INFINITY));
    let reacher = build(ProMpConfig {
        common: MpCommon {
            num_dof: 5,
            ..MpCommon::promp()
        },
    });
    assert_eq!(reacher.num_params(), 25);
    // DMP and ProDMP carry a goal per DoF unless it is disabled.
    assert_eq!(
        build(DmpConfig {
            common: MpCommon {
                num_dof: 7,
                ..MpCommon::dmp()
            },
            ..Default::default()
        })
        .num_params(),
        42
    );
    assert_eq!(
        build(ProDmpConfig {
            common: MpCommon {
                num_dof: 7,
                learn_tau: true,
                ..MpCommon::prodmp()
            },
            disable_goal: true,
            ..Default::default()
        })
        .num_params(),
        36
    );
}

/// Default τ/delay bounds are [2dt, duration] and [0, duration − 2dt].
#[test]
fn default_phase_bounds() {
    let mp = build(ProMpConfig {
        common: MpCommon {
            learn_tau: true,
            learn_delay: true,
            duration: 2.0,
            dt: 0.02,
            ..MpCommon::promp()
        },
    });
    assert_eq!(mp.tau_bounds(), (0.04, 2.0));
    assert_eq!(mp.delay_bounds(), (0.0, 2.0 - 0.04));
}

/// Zero weights give the constant trajectory at y₀ with zero velocity (zero-start padding
/// in use), and the zero trajectory without padding.
#[test]
fn zero_weights_hold_the_initial_position() {
    let mut r = rng(1);
    for learn in [false, true] {
        let mp = build(ProMpConfig {
            common: MpCommon {
                num_dof: 7,
                learn_tau: learn,
                learn_delay: learn,
                ..MpCommon::promp()
            },
        });
        let mut params = vec![0.0; mp.num_params()];
        if learn {
            params[0] = 1.3;
            params[1] = 0.2;
        }
        let y0 = uniform(&mut r, 7, -1.0, 1.0);
        let v0 = uniform(&mut r, 7, -1.0, 1.0);
        let (pos, vel) = eval(&mp, &params, 0.0, &y0, &v0, mp.default_times());
        for t in 0..mp.num_times() {
            assert_eq!(&pos[t * 7..(t + 1) * 7], &y0[..], "time index {t}");
        }
        assert!(vel.iter().all(|v| *v == 0.0));
    }
    let mp = build(ProMpConfig {
        common: MpCommon {
            num_dof: 2,
            num_basis_zero_start: 0,
            ..MpCommon::promp()
        },
    });
    let (pos, _) = eval(
        &mp,
        &vec![0.0; mp.num_params()],
        0.0,
        &[3.0, 4.0],
        &[0.0; 2],
        mp.default_times(),
    );
    assert!(pos.iter().all(|v| *v == 0.0));
}

/// The crate's positions equal the formula evaluated directly, including before the delay
/// and after the end of the movement, with learned and clipped τ and delay.
#[test]
fn positions_match_the_formula() {
    let mut r = rng(2);
    let c = ProMpConfig {
        common: MpCommon {
            num_dof: 3,
            num_basis: 4,
            num_basis_zero_start: 1,
            num_basis_zero_goal: 1,
            weight_scale: 0.7,
            learn_tau: true,
            learn_delay: true,
            ..MpCommon::promp()
        },
    };
    let mp = build(c.clone());
    let times = grid(-0.1, 2.5, 131);
    let mut worst: f64 = 0.0;
    for _ in 0..10 {
        let mut params = random_params(&mp, &mut r, 2.0);
        // Push τ outside its bounds sometimes: the trajectory uses the clipped value.
        params[0] = r.random_range(-0.5..3.0);
        let y0 = uniform(&mut r, 3, -1.0, 1.0);
        let (pos, _) = eval(&mp, &params, 0.0, &y0, &[0.0; 3], &times);
        worst = worst.max(max_abs_diff(&pos, &promp_direct(&c, &params, &y0, &times)));
    }
    assert!(
        worst < EXACT_TOL,
        "largest deviation from the formula: {worst}"
    );
}

/// The analytic velocities agree with central differences of the positions (to O(h²)),
/// and the reference's forward difference converges to them at first order in dt.
#[test]
fn analytic_velocity_matches_finite_differences() {
    let mut r = rng(3);
    let c = ProMpConfig {
        common: MpCommon {
            num_dof: 4,
            duration: 2.0,
            ..MpCommon::promp()
        },
    };
    let mp = build(c.clone());
    let params = random_params(&mp, &mut r, 1.0);
    let y0 = uniform(&mut r, 4, -1.0, 1.0);

    // Central differences at interior points.
    let h = 1e-6;
    let times = grid(0.05, 1.95, 77);
    let (_, vel) = eval(&mp, &params, 0.0, &y0, &[0.0; 4], &times);
    let plus: Vec<f64> = times.iter().map(|t| t + h).collect();
    let minus: Vec<f64> = times.iter().map(|t| t - h).collect();
    let (pp, _) = eval(&mp, &params, 0.0, &y0, &[0.0; 4], &plus);
    let (pm, _) = eval(&mp, &params, 0.0, &y0, &[0.0; 4], &minus);
    let central: Vec<f64> = pp
        .iter()
        .zip(&pm)
        .map(|(a, b)| (a - b) / (2.0 * h))
        .collect();
    let err = max_abs_diff(&vel, &central);
    assert!(err < 1e-6, "largest central-difference deviation: {err}");

    // Forward differences on the output grid, last value repeated (MP_PyTorch's choice).
    let mut errors = Vec::new();
    for dt in [0.02, 0.01, 0.005] {
        let mp = build(ProMpConfig {
            common: MpCommon { dt, ..c.common },
        });
        let times = mp.default_times().to_vec();
        let (pos, vel) = eval(&mp, &params, 0.0, &y0, &[0.0; 4], &times);
        let d = 4;
        let nt = times.len();
        let mut fwd = vec![0.0; nt * d];
        for t in 0..nt - 1 {
            for j in 0..d {
                fwd[t * d + j] =
                    (pos[(t + 1) * d + j] - pos[t * d + j]) / (times[t + 1] - times[t]);
            }
        }
        for j in 0..d {
            fwd[(nt - 1) * d + j] = fwd[(nt - 2) * d + j];
        }
        errors.push(max_abs_diff(&vel, &fwd));
    }
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (1.7..2.3).contains(&ratio),
            "halving dt should halve the error: {errors:?}"
        );
    }
}

/// A learned delay holds the start position (zero velocity) before the delay, a learned τ
/// holds the end position after delay + τ.
#[test]
fn delay_and_duration_hold_the_ends() {
    let mut r = rng(4);
    let mp = build(ProMpConfig {
        common: MpCommon {
            num_dof: 2,
            learn_tau: true,
            learn_delay: true,
            duration: 2.0,
            dt: 0.01,
            ..MpCommon::promp()
        },
    });
    let mut params = random_params(&mp, &mut r, 1.0);
    params[0] = 0.8;
    params[1] = 0.5;
    let y0 = [0.3, -0.2];
    let times = mp.default_times().to_vec();
    let (pos, vel) = eval(&mp, &params, 0.0, &y0, &[0.0; 2], &times);
    let (start, _) = eval(&mp, &params, 0.0, &y0, &[0.0; 2], &[0.5]);
    let (end, _) = eval(&mp, &params, 0.0, &y0, &[0.0; 2], &[1.3]);
    let mut moved = false;
    for (i, &t) in times.iter().enumerate() {
        let p = &pos[i * 2..i * 2 + 2];
        let v = &vel[i * 2..i * 2 + 2];
        if t < 0.5 {
            assert_eq!(p, &start[..], "before the delay at t = {t}");
            assert_eq!(v, &[0.0, 0.0], "velocity before the delay at t = {t}");
        } else if t > 1.3 + 1e-9 {
            assert_eq!(p, &end[..], "after the end at t = {t}");
            assert_eq!(v, &[0.0, 0.0], "velocity after the end at t = {t}");
        } else {
            moved |= v.iter().any(|x| x.abs() > 1e-6);
        }
    }
    assert!(moved, "the movement happens between delay and delay + τ");
}

/// τ and delay outside their bounds are clipped for the trajectory; `tau` and `delay`
/// report the raw values and `clip_params` the clipped ones.
#[test]
fn phase_parameters_are_clipped() {
    let mut r = rng(5);
    let mp = build(ProMpConfig {
        common: MpCommon {
            num_dof: 2,
            learn_tau: true,
            learn_delay: true,
            tau_bounds: Some((0.8, 1.5)),
            delay_bounds: Some((0.05, 0.15)),
            ..MpCommon::promp()
        },
    });
    let mut raw = random_params(&mp, &mut r, 1.0);
    raw[0] = 3.0;
    raw[1] = -1.0;
    assert_eq!((mp.tau(&raw), mp.delay(&raw)), (3.0, -1.0));
    let mut clipped = vec![0.0; mp.num_params()];
    mp.clip_params(&raw, &mut clipped).expect("lengths match");
    assert_eq!((clipped[0], clipped[1]), (1.5, 0.05));
    assert_eq!(&clipped[2..], &raw[2..]);
    let times = mp.default_times();
    let y0 = [0.1, 0.2];
    assert_eq!(
        eval(&mp, &raw, 0.0, &y0, &[0.0; 2], times),
        eval(&mp, &clipped, 0.0, &y0, &[0.0; 2], times)
    );
    assert!(mp.tau(&[]).is_nan());
}

/// Batched evaluation equals one-by-one evaluation, and the pre-computed default grid
/// equals evaluating one time point at a time, for 1, 7 and 11 DoF (one and two groups
/// of eight), with fixed and with learned phase parameters.
#[test]
fn all_evaluation_paths_agree() {
    let mut r = rng(6);
    for num_dof in [1, 7, 11] {
        for learn in [false, true] {
            let mp = build(ProMpConfig {
                common: MpCommon {
                    num_dof,
                    learn_tau: learn,
                    learn_delay: learn,
                    ..MpCommon::promp()
                },
            });
            check_paths(&mp, &mut r);
        }
    }
}

/// Shared by the ProMP, ProDMP and DMP path tests.
fn check_paths(mp: &MovementPrimitive, r: &mut rand_chacha::ChaCha8Rng) {
    let batch = 5;
    let d = mp.num_dof();
    let np = mp.num_params();
    let params: Vec<f64> = (0..batch).flat_map(|_| random_params(mp, r, 1.0)).collect();
    let y0 = uniform(r, batch * d, -1.0, 1.0);
    let v0 = vec![0.0; batch * d];
    let times = mp.default_times().to_vec();
    let n = times.len() * d;
    let (mut pos, mut vel) = (vec![0.0; batch * n], vec![0.0; batch * n]);
    mp.trajectories_into(&params, 0.0, &y0, &v0, &times, &mut pos, &mut vel)
        .expect("valid batch");
    let mut worst: f64 = 0.0;
    for b in 0..batch {
        let p = &params[b * np..(b + 1) * np];
        let (y, v) = (&y0[b * d..(b + 1) * d], &v0[b * d..(b + 1) * d]);
        let (sp, sv) = eval(mp, p, 0.0, y, v, &times);
        worst = worst.max(max_abs_diff(&sp, &pos[b * n..(b + 1) * n]));
        worst = worst.max(max_abs_diff(&sv, &vel[b * n..(b + 1) * n]));
        for (i, &t) in times.iter().enumerate() {
            let (tp, tv) = eval(mp, p, 0.0, y, v, &[t]);
            worst = worst.max(max_abs_diff(&tp, &sp[i * d..(i + 1) * d]));
            worst = worst.max(max_abs_diff(&tv, &sv[i * d..(i + 1) * d]));
        }
    }
    assert!(
        worst < EXACT_TOL,
        "largest disagreement between paths: {worst}"
    );
}

/// Positions are affine in the weights: removing y₀, they are linear.
#[test]
fn positions_are_linear_in_the_weights() {
    let mut r = rng(7);
    let mp = build(ProMpConfig {
        common: MpCommon {
            num_dof: 3,
            ..MpCommon::promp()
        },
    });
    let (a, b) = (
        random_params(&mp, &mut r, 1.0),
        random_params(&mp, &mut r, 1.0),
    );
    let combo: Vec<f64> = a.iter().zip(&b).map(|(x, y)| 2.0 * x - 0.5 * y).collect();
    let y0 = [0.0; 3];
    let times = mp.default_times();
    let (pa, va) = eval(&mp, &a, 0.0, &y0, &y0, times);
    let (pb, vb) = eval(&mp, &b, 0.0, &y0, &y0, times);
    let (pc, vc) = eval(&mp, &combo, 0.0, &y0, &y0, times);
    let lin_p: Vec<f64> = pa.iter().zip(&pb).map(|(x, y)| 2.0 * x - 0.5 * y).collect();
    let lin_v: Vec<f64> = va.iter().zip(&vb).map(|(x, y)| 2.0 * x - 0.5 * y).collect();
    let err = max_abs_diff(&pc, &lin_p).max(max_abs_diff(&vc, &lin_v));
    assert!(err < EXACT_TOL, "largest deviation from linearity: {err}");
}

/// Random configurations (DoF, basis counts, padding, bandwidth, learned phase): the
/// batched output equals the directly evaluated formula.
#[test]
fn random_configurations_match_the_formula() {
    let config = PropConfig {
        cases: 48,
        failure_persistence: None,
        ..PropConfig::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
    let strategy = (
        1usize..10,
        1usize..8,
        0usize..3,
        0usize..3,
        1.0f64..4.0,
        any::<bool>(),
        any::<bool>(),
        any::<u64>(),
    );
    runner
        .run(
            &strategy,
            |(num_dof, num_basis, zs, zg, b, learn_tau, learn_delay, seed)| {
                let c = ProMpConfig {
                    common: MpCommon {
                        num_dof,
                        num_basis,
                        num_basis_zero_start: zs,
                        num_basis_zero_goal: zg,
                        basis_bandwidth_factor: b,
                        learn_tau,
                        learn_delay,
                        weight_scale: 0.5,
                        ..MpCommon::promp()
                    },
                };
                let mp = build(c.clone());
                let mut r = rng(seed);
                let batch = 3;
                let np = mp.num_params();
                let params: Vec<f64> = (0..batch)
                    .flat_map(|_| random_params(&mp, &mut r, 1.0))
                    .collect();
                let y0 = uniform(&mut r, batch * num_dof, -1.0, 1.0);
                let v0 = vec![0.0; batch * num_dof];
                let times = mp.default_times().to_vec();
                let n = times.len() * num_dof;
                let (mut pos, mut vel) = (vec![0.0; batch * n], vec![0.0; batch * n]);
                mp.trajectories_into(&params, 0.0, &y0, &v0, &times, &mut pos, &mut vel)
                    .expect("valid batch");
                for bi in 0..batch {
                    let direct = promp_direct(
                        &c,
                        &params[bi * np..(bi + 1) * np],
                        &y0[bi * num_dof..(bi + 1) * num_dof],
                        &times,
                    );
                    let err = max_abs_diff(&direct, &pos[bi * n..(bi + 1) * n]);
                    prop_assert!(err < EXACT_TOL, "deviation {} for {:?}", err, c);
                }
                Ok(())
            },
        )
        .expect("all cases pass");
}
