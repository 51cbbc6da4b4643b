//! DMP: rest state, convergence to the goal, the exact semi-implicit Euler scheme, first-
//! order convergence to an independent RK4 solution, delay handling and evaluation paths.

mod common;

use common::{
    build, dmp_forcing, eval, grid, max_abs_diff, random_params, rk4_positions, rng, uniform,
};
use movprim::basis::NormalizedRbf;
use movprim::{DmpConfig, MovementPrimitive, MpCommon, MpError, phase};

/// Agreement of two evaluations of the same recursion (rounding only).
const EXACT_TOL: f64 = 1e-11;

/// Config used by most tests: 2 DoF, 6 basis, τ = duration = 1.5 s.
fn config() -> DmpConfig {
    DmpConfig {
        common: MpCommon {
            num_dof: 2,
            num_basis: 6,
            weight_scale: 10.0,
            duration: 1.5,
            dt: 0.01,
            ..MpCommon::dmp()
        },
        goal_scale: 1.0,
        ..Default::default()
    }
}

/// The scheme of the spec written out for one DoF: acceleration from the state and phase
/// at t_{i−1}, then v += Δs acc, y += Δs v; reports y and v/τ.
#[allow(clippy::too_many_arguments)]
fn euler_direct(
    c: &DmpConfig,
    w: &[f64],
    goal: f64,
    y0: f64,
    v0: f64,
    tau: f64,
    delay: f64,
    init_time: f64,
    times: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let total = c.common.num_basis + c.common.num_basis_zero_start + c.common.num_basis_zero_goal;
    let basis = NormalizedRbf::exponential(total, c.common.basis_bandwidth_factor, c.alpha_phase);
    let (alpha, beta) = (c.alpha, c.alpha / 4.0);
    let g = c.goal_scale * goal;
    let (mut y, mut v) = (y0, tau * v0);
    let mut prev = init_time;
    let (mut ys, mut vs) = (Vec::new(), Vec::new());
    for &t in times {
        let s_prev = phase::scaled_time(prev, tau, delay);
        let ds = phase::scaled_time(t, tau, delay) - s_prev;
        let acc = alpha * (beta * (g - y) - v) + dmp_forcing(c, &basis, s_prev, w);
        v += ds * acc;
        y += ds * v;
        ys.push(y);
        vs.push(v / tau);
        prev = t;
    }
    (ys, vs)
}

/// Zero weights with the goal at y₀ and no initial velocity is the rest state.
#[test]
fn rest_state_is_kept() {
    let mp = build(config());
    let y0 = [0.4, -1.2];
    let mut params = vec![0.0; mp.num_params()];
    let wpd = mp.weights_per_dof();
    params[wpd - 1] = y0[0];
    params[2 * wpd - 1] = y0[1];
    let (pos, vel) = eval(&mp, &params, 0.0, &y0, &[0.0; 2], mp.default_times());
    for t in 0..mp.num_times() {
        assert_eq!(&pos[t * 2..t * 2 + 2], &y0[..]);
    }
    assert!(vel.iter().all(|v| *v == 0.0));
}

/// Without forcing the critically damped system reaches the goal by s = 1:
/// |y − g| ≤ (1 + α/2) e^{−α/2} |y₀ − g| ≈ 5e-5 |y₀ − g| (Euler adds O(dt)).
#[test]
fn converges_to_the_goal() {
    let mp = build(config());
    let wpd = mp.weights_per_dof();
    let mut params = vec![0.0; mp.num_params()];
    params[wpd - 1] = 1.0;
    params[2 * wpd - 1] = -2.0;
    let (pos, _) = eval(
        &mp,
        &params,
        0.0,
        &[0.0, 0.0],
        &[0.0; 2],
        mp.default_times(),
    );
    let last = &pos[pos.len() - 2..];
    assert!((last[0] - 1.0).abs() < 2e-3, "final position {last:?}");
    assert!((last[1] + 2.0).abs() < 4e-3, "final position {last:?}");
}

/// The crate reproduces the scheme step by step, including a learned delay (state held
/// before it), a learned τ, a non-zero initial velocity and a start at a later time.
#[test]
fn follows_the_semi_implicit_euler_scheme() {
    let mut r = rng(11);
    let c = DmpConfig {
        common: MpCommon {
            learn_tau: true,
            learn_delay: true,
            num_basis_zero_start: 1,
            ..config().common
        },
        ..config()
    };
    let mp = build(c.clone());
    let wpd = mp.weights_per_dof();
    let mut worst: f64 = 0.0;
    for (init_time, with_vel) in [(0.0, false), (0.3, true)] {
        let mut params = random_params(&mp, &mut r, 3.0);
        params[0] = 1.1;
        params[1] = if with_vel { 0.2 } else { 0.25 };
        let y0 = uniform(&mut r, 2, -1.0, 1.0);
        let v0 = if with_vel {
            uniform(&mut r, 2, -1.0, 1.0)
        } else {
            vec![0.0; 2]
        };
        let times: Vec<f64> = mp.default_times().iter().map(|t| t + init_time).collect();
        let (pos, vel) = eval(&mp, &params, init_time, &y0, &v0, &times);
        for d in 0..2 {
            let w = &params[2 + d * wpd..2 + (d + 1) * wpd];
            let (ys, vs) = euler_direct(
                &c,
                &w[..c.common.num_basis],
                w[c.common.num_basis],
                y0[d],
                v0[d],
                1.1,
                params[1],
                init_time,
                &times,
            );
            for (i, (y, v)) in ys.iter().zip(&vs).enumerate() {
                worst = worst
                    .max((pos[i * 2 + d] - y).abs())
                    .max((vel[i * 2 + d] - v).abs());
            }
        }
        if !with_vel {
            // Held before the delay.
            for (i, &t) in times.iter().enumerate() {
                if t < 0.25 {
                    assert_eq!(&pos[i * 2..i * 2 + 2], &y0[..], "t = {t}");
                }
            }
        }
    }
    assert!(
        worst < EXACT_TOL,
        "largest deviation from the scheme: {worst}"
    );
}

/// Semi-implicit Euler is first order: against a fine RK4 solution the error halves
/// when dt halves.
#[test]
fn converges_at_first_order() {
    let mut r = rng(12);
    let c = config();
    let w: Vec<f64> = uniform(&mut r, c.common.num_basis, -3.0, 3.0);
    let goal = 0.7;
    // s · duration is a multiple of every dt below, so the check times are grid points.
    let s_check = [0.2, 0.4, 0.6, 0.8, 1.0];
    let reference = rk4_positions(&c, &w, goal, 0.2, &s_check);
    let mut errors = Vec::new();
    for dt in [0.004, 0.002, 0.001] {
        let mp = build(DmpConfig {
            common: MpCommon {
                dt,
                num_dof: 1,
                ..c.common
            },
            ..c.clone()
        });
        let mut params = w.clone();
        params.push(goal);
        let times: Vec<f64> = s_check.iter().map(|s| s * c.common.duration).collect();
        // Integrate on the full grid, then read the check times.
        let (pos, _) = eval(&mp, &params, 0.0, &[0.2], &[0.0], mp.default_times());
        let got: Vec<f64> = times
            .iter()
            .map(|t| pos[(t / dt).round() as usize - 1])
            .collect();
        errors.push(max_abs_diff(&got, &reference));
    }
    for e in errors.windows(2) {
        let ratio = e[0] / e[1];
        assert!(
            (1.7..2.3).contains(&ratio),
            "errors should halve with dt: {errors:?}"
        );
    }
}

/// A first time equal to `init_time` reports the initial state; times going backwards
/// are a typed error.
#[test]
fn time_ordering() {
    let mp = build(config());
    let params = vec![0.5; mp.num_params()];
    let (pos, vel) = eval(&mp, &params, 0.2, &[1.0, 2.0], &[0.1, 0.2], &[0.2, 0.3]);
    assert_eq!(&pos[..2], &[1.0, 2.0]);
    assert!(max_abs_diff(&vel[..2], &[0.1, 0.2]) < EXACT_TOL);
    let (mut p, mut v) = (vec![0.0; 4], vec![0.0; 4]);
    let err = mp
        .trajectory_into(
            &params,
            0.2,
            &[1.0, 2.0],
            &[0.0; 2],
            &[0.3, 0.25],
            &mut p,
            &mut v,
        )
        .unwrap_err();
    assert!(
        matches!(err, MpError::TimesNotIncreasing { index: 1, .. }),
        "{err}"
    );
    let err = mp
        .trajectory_into(
            &params,
            0.5,
            &[1.0, 2.0],
            &[0.0; 2],
            &[0.3, 0.6],
            &mut p,
            &mut v,
        )
        .unwrap_err();
    assert!(
        matches!(err, MpError::TimesNotIncreasing { index: 0, .. }),
        "{err}"
    );
}

/// The cached default-grid path, the chunked shared-phase path (a later start), the
/// per-sample path (learned τ set to the fixed value) and batches (interleaved blocks of
/// four plus a remainder) agree, for 1, 7 and 11 DoF.
#[test]
fn evaluation_paths_agree() {
    let mut r = rng(13);
    for num_dof in [1, 7, 11] {
        for init_time in [0.0, 0.1] {
            let fixed = build(DmpConfig {
                common: MpCommon {
                    num_dof,
                    ..config().common
                },
                ..config()
            });
            let learned = build(DmpConfig {
                common: MpCommon {
                    num_dof,
                    learn_tau: true,
                    ..config().common
                },
                ..config()
            });
            let batch = 6;
            let np = fixed.num_params();
            let params: Vec<f64> = (0..batch)
                .flat_map(|_| random_params(&fixed, &mut r, 2.0))
                .collect();
            let y0 = uniform(&mut r, batch * num_dof, -1.0, 1.0);
            let v0 = uniform(&mut r, batch * num_dof, -1.0, 1.0);
            let times: Vec<f64> = fixed
                .default_times()
                .iter()
                .map(|t| t + init_time)
                .collect();
            let n = times.len() * num_dof;
            let (mut pos, mut vel) = (vec![0.0; batch * n], vec![0.0; batch * n]);
            fixed
                .trajectories_into(&params, init_time, &y0, &v0, &times, &mut pos, &mut vel)
                .expect("valid batch");
            let mut worst: f64 = 0.0;
            for b in 0..batch {
                let p = &params[b * np..(b + 1) * np];
                let mut pl = vec![fixed.duration()];
                pl.extend_from_slice(p);
                let (y, v) = (
                    &y0[b * num_dof..(b + 1) * num_dof],
                    &v0[b * num_dof..(b + 1) * num_dof],
                );
                let (lp, lv) = eval(&learned, &pl, init_time, y, v, &times);
                worst = worst.max(max_abs_diff(&lp, &pos[b * n..(b + 1) * n]));
                worst = worst.max(max_abs_diff(&lv, &vel[b * n..(b + 1) * n]));
            }
            assert!(
                worst < EXACT_TOL,
                "largest disagreement ({num_dof} DoF, start {init_time}): {worst}"
            );
        }
    }
}

/// A non-zero initial velocity before the delay is inconsistent (the system is held):
/// typed error, as in the reference.
#[test]
fn velocity_before_delay_is_rejected() {
    let mp: MovementPrimitive = build(DmpConfig {
        common: MpCommon {
            delay: 0.1,
            ..config().common
        },
        ..config()
    });
    let times = grid(0.02, 1.0, 10);
    let (mut p, mut v) = (vec![0.0; 22], vec![0.0; 22]);
    let err = mp
        .trajectory_into(
            &vec![0.0; mp.num_params()],
            0.0,
            &[0.0; 2],
            &[0.1, 0.0],
            &times,
            &mut p,
            &mut v,
        )
        .unwrap_err();
    assert!(matches!(err, MpError::VelocityBeforeDelay { .. }), "{err}");
    assert_eq!(err.field(), Some("init_vel"));
}
