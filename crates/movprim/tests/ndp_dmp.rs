//! The NDP-formulation DMP: rest at the goal, the first Euler sub-step written out, the
//! unforced solution against the analytic critically damped one (first-order convergence),
//! the phase recursion against its closed form, linearity in the weights, translation
//! invariance, velocity units and input validation.

mod common;

use common::{max_abs_diff, rng, uniform};
use movprim::{MpError, NdpDmp, NdpDmpConfig};

/// Agreement of two evaluations that differ only by rounding.
const EXACT_TOL: f64 = 1e-11;
/// Relative agreement of the recursive phase with (1 − a_x dt)^k.
const PHASE_TOL: f64 = 1e-12;
/// Fine-step agreement with the analytic solution at dt = 1/(5·4000), relative to the
/// motion's scale (the Euler error is O(dt); measured 9.8e-5).
const ANALYTIC_TOL: f64 = 2e-4;
/// Halving dt must shrink the error by this factor at least (first order: about 2).
const CONVERGENCE_RATIO: f64 = 1.8;

fn build(config: NdpDmpConfig) -> NdpDmp {
    config.build().expect("valid config")
}

/// The critically damped unforced solution ÿ = α(β(g − y) − ẏ), β = α/4, at time t:
/// y = g + (e₀ + (v₀ + ω e₀) t) e^{−ω t}, ω = α/2, e₀ = y₀ − g, and its derivative.
fn analytic(alpha: f64, y0: f64, v0: f64, g: f64, t: f64) -> (f64, f64) {
    let w = alpha / 2.0;
    let e0 = y0 - g;
    let c = v0 + w * e0;
    let decay = (-w * t).exp();
    (g + (e0 + c * t) * decay, (c - w * (e0 + c * t)) * decay)
}

#[test]
fn rests_at_the_goal_whatever_the_weights() {
    let dmp = build(NdpDmpConfig::default());
    let mut r = rng(1);
    let dof = 3;
    let goal = uniform(&mut r, dof, -2.0, 2.0);
    let zero = vec![0.0; dof];
    for weights in [
        vec![0.0; dof * dmp.num_basis()],
        uniform(&mut r, dof * dmp.num_basis(), -100.0, 100.0),
    ] {
        let (pos, vel) = dmp.integrate(&goal, &zero, &goal, &weights).unwrap();
        let worst_pos = (0..pos.len())
            .map(|i| (pos[i] - goal[i % dof]).abs())
            .fold(0.0, f64::max);
        let worst_vel = vel.iter().map(|v| v.abs()).fold(0.0, f64::max);
        // The forcing carries the factor (g − y₀), so it vanishes at y₀ = g exactly.
        assert_eq!(worst_pos, 0.0, "position moved by {worst_pos:e}");
        assert_eq!(worst_vel, 0.0, "velocity moved by {worst_vel:e}");
    }
}

#[test]
fn one_sub_step_is_the_specified_explicit_euler_step() {
    // T = l = 1: one step of dt = 1 from x = 1.
    let (n, alpha, ax) = (4usize, 7.0, 0.6);
    let dmp = build(NdpDmpConfig {
        num_basis: n,
        segment_steps: 1,
        substeps: 1,
        alpha,
        alpha_phase: ax,
        segment_duration: 1.0,
    });
    let mut r = rng(2);
    for _ in 0..5 {
        let p = uniform(&mut r, 3, -2.0, 2.0);
        let (y0, z0, g) = (p[0], p[1], p[2]);
        let w = uniform(&mut r, n, -20.0, 20.0);
        let c: Vec<f64> = (0..n)
            .map(|k| (-ax * k as f64 / (n - 1) as f64).exp())
            .collect();
        let psi: Vec<f64> = (0..n)
            .map(|k| (-(n as f64).powf(1.5) / (c[k] * ax) * (1.0 - c[k]).powi(2)).exp())
            .collect();
        let f = psi.iter().zip(&w).map(|(p, w)| p * w).sum::<f64>() / psi.iter().sum::<f64>()
            * (g - y0);
        let want_y = y0 + z0;
        let want_z = z0 + alpha * (alpha / 4.0 * (g - y0) - z0) + f;
        let (pos, vel) = dmp.integrate(&[y0], &[z0], &[g], &w).unwrap();
        let err = (pos[0] - want_y).abs().max((vel[0] - want_z).abs());
        assert!(
            err < EXACT_TOL * want_z.abs().max(1.0),
            "first step off by {err:e}"
        );
    }
}

/// Largest error of the unforced DMP against the analytic solution at the step ends,
/// relative to the motion's scale.
fn unforced_error(substeps: usize) -> f64 {
    let cfg = NdpDmpConfig {
        substeps,
        ..NdpDmpConfig::default()
    };
    let dmp = build(cfg.clone());
    let t_steps = cfg.segment_steps;
    let mut worst = 0.0f64;
    for (y0, v0, g) in [(0.3, -1.2, 1.7), (-0.5, 2.0, -1.0), (1.0, 0.0, 1.5)] {
        let w = vec![0.0; cfg.num_basis];
        let (pos, vel) = dmp.integrate(&[y0], &[v0], &[g], &w).unwrap();
        let scale = (g - y0).abs().max(v0.abs()).max(1.0);
        for t in 0..t_steps {
            let (y, v) = analytic(cfg.alpha, y0, v0, g, (t + 1) as f64 / t_steps as f64);
            worst = worst.max((pos[t] - y).abs() / scale);
            worst = worst.max((vel[t] - v).abs() / (cfg.alpha * scale));
        }
    }
    worst
}

#[test]
fn unforced_dmp_converges_to_the_critically_damped_solution() {
    let coarse = unforced_error(2000);
    let fine = unforced_error(4000);
    assert!(fine < ANALYTIC_TOL, "largest relative error {fine:e}");
    assert!(
        coarse / fine > CONVERGENCE_RATIO,
        "halving dt shrank the error only from {coarse:e} to {fine:e}"
    );
}

#[test]
fn phase_is_the_euler_canonical_system() {
    let dmp = build(NdpDmpConfig {
        alpha_phase: 1.7,
        ..NdpDmpConfig::default()
    });
    let mut worst = 0.0f64;
    for k in 0..=dmp.total_substeps() {
        let want = (1.0 - 1.7 * dmp.dt()).powi(k as i32);
        worst = worst.max((dmp.phase(k) - want).abs() / want);
    }
    assert!(worst < PHASE_TOL, "largest relative error {worst:e}");
    // Centres run from x = 1 down to exp(−a_x), h_k c_k a_x = N^1.5.
    let n = dmp.num_basis() as f64;
    assert!((dmp.centres()[0] - 1.0).abs() < PHASE_TOL);
    assert!((dmp.centres()[dmp.num_basis() - 1] - (-1.7f64).exp()).abs() < PHASE_TOL);
    for (h, c) in dmp.widths().iter().zip(dmp.centres()) {
        assert!((h * c * 1.7 / n.powf(1.5) - 1.0).abs() < PHASE_TOL);
    }
    // The forcing basis sums to the phase.
    let mut out = vec![0.0; dmp.num_basis()];
    for k in [0, 7, 23, 40] {
        let x = dmp.phase(k);
        dmp.forcing_basis(x, &mut out).unwrap();
        assert!((out.iter().sum::<f64>() - x).abs() < PHASE_TOL);
    }
}

#[test]
fn response_is_affine_in_the_weights_and_translation_invariant() {
    let dmp = build(NdpDmpConfig::default());
    let n = dmp.num_basis();
    let mut r = rng(3);
    let dof = 2;
    let y0 = uniform(&mut r, dof, -1.0, 1.0);
    let yd0 = uniform(&mut r, dof, -3.0, 3.0);
    let goal = uniform(&mut r, dof, -2.0, 2.0);
    let w1 = uniform(&mut r, dof * n, -50.0, 50.0);
    let w2 = uniform(&mut r, dof * n, -50.0, 50.0);
    let run = |y0: &[f64], g: &[f64], w: &[f64]| dmp.integrate(y0, &yd0, g, w).unwrap();
    let (p0, v0) = run(&y0, &goal, &vec![0.0; dof * n]);
    let (p1, v1) = run(&y0, &goal, &w1);
    let (p2, v2) = run(&y0, &goal, &w2);
    let sum: Vec<f64> = w1.iter().zip(&w2).map(|(a, b)| a + b).collect();
    let (p12, v12) = run(&y0, &goal, &sum);
    let comb = |a: &[f64], b: &[f64], base: &[f64]| -> Vec<f64> {
        (0..a.len()).map(|i| a[i] + b[i] - base[i]).collect()
    };
    let err =
        max_abs_diff(&p12, &comb(&p1, &p2, &p0)).max(max_abs_diff(&v12, &comb(&v1, &v2, &v0)));
    assert!(err < 1e3 * EXACT_TOL, "superposition off by {err:e}");
    // The weights matter: the forced and unforced positions differ.
    assert!(max_abs_diff(&p1, &p0) > 1e-2);
    // Shifting start and goal together shifts the positions and keeps the velocities.
    let shift = 0.37;
    let ys: Vec<f64> = y0.iter().map(|v| v + shift).collect();
    let gs: Vec<f64> = goal.iter().map(|v| v + shift).collect();
    let (ps, vs) = run(&ys, &gs, &w1);
    let moved: Vec<f64> = p1.iter().map(|v| v + shift).collect();
    let err = max_abs_diff(&ps, &moved).max(max_abs_diff(&vs, &v1));
    assert!(err < 1e3 * EXACT_TOL, "translation off by {err:e}");
}

#[test]
fn segment_duration_only_converts_velocities() {
    let d = 0.25;
    let unit = build(NdpDmpConfig::default());
    let timed = build(NdpDmpConfig {
        segment_duration: d,
        ..NdpDmpConfig::default()
    });
    let mut r = rng(4);
    let w = uniform(&mut r, unit.num_basis(), -30.0, 30.0);
    let (y0, yd0, g) = (0.2, 1.4, -0.6);
    let (pu, vu) = unit.integrate(&[y0], &[yd0 * d], &[g], &w).unwrap();
    let (pt, vt) = timed.integrate(&[y0], &[yd0], &[g], &w).unwrap();
    let scaled: Vec<f64> = vu.iter().map(|v| v / d).collect();
    let err = max_abs_diff(&pu, &pt).max(max_abs_diff(&vt, &scaled));
    assert!(err < EXACT_TOL * 1e2, "unit conversion off by {err:e}");
}

#[test]
fn bad_settings_and_inputs_are_errors() {
    let too_few = NdpDmpConfig {
        num_basis: 1,
        ..NdpDmpConfig::default()
    };
    assert!(matches!(
        too_few.build(),
        Err(MpError::TooFewBasisFunctions { num_basis: 1, .. })
    ));
    let zero_l = NdpDmpConfig {
        substeps: 0,
        ..NdpDmpConfig::default()
    };
    assert_eq!(
        zero_l.build().unwrap_err(),
        MpError::ZeroCount { name: "substeps" }
    );
    let bad_alpha = NdpDmpConfig {
        alpha: f64::NAN,
        ..NdpDmpConfig::default()
    };
    assert_eq!(bad_alpha.build().unwrap_err().field(), Some("alpha"));
    let dmp = build(NdpDmpConfig::default());
    let w = vec![0.0; 5];
    assert!(matches!(
        dmp.integrate(&[0.0], &[0.0], &[1.0], &w[..4]),
        Err(MpError::LengthMismatch {
            name: "weights",
            ..
        })
    ));
    assert!(matches!(
        dmp.integrate(&[0.0], &[f64::INFINITY], &[1.0], &w),
        Err(MpError::NonFiniteInput { name: "yd0", .. })
    ));
    assert!(matches!(
        dmp.integrate(&[], &[], &[], &[]),
        Err(MpError::ZeroCount { name: "y0" })
    ));
}

#[test]
fn config_takes_defaults_and_refuses_unknown_fields() {
    let parsed: NdpDmpConfig = toml::from_str("substeps = 3\nsegment_duration = 0.1").unwrap();
    assert_eq!(
        parsed,
        NdpDmpConfig {
            substeps: 3,
            segment_duration: 0.1,
            ..NdpDmpConfig::default()
        }
    );
    assert!(toml::from_str::<NdpDmpConfig>("sub_steps = 3").is_err());
    let back: NdpDmpConfig =
        serde_json::from_str(&serde_json::to_string(&parsed).unwrap()).unwrap();
    assert_eq!(back, parsed);
}
