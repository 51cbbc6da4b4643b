//! NDP: the in-network DMP against movprim's NDP-formulation DMP and a step-by-step f64
//! integrator, its gradients against finite differences, learning on the point mass, and
//! smoke runs on reacher and box pushing (determinism, checkpoint → resume).
//!
//! The DMP inside the policy ([`DmpIntegrator`], f32, the Euler recursion in closed form)
//! is checked against `movprim::NdpDmp` (f64, the recursion sub-step by sub-step) for the
//! same goal, weights and initial state, over random parameters and several integrator
//! settings (`in_network_dmp_equals_movprims_ndp_dmp`). movprim's standard DMP
//! (`movprim::DmpConfig`) is a different formulation — semi-implicit Euler, closed-form
//! phase `exp(−α_z s)`, no `(g − y₀)` amplitude factor, its own basis widths — so it can
//! only meet NDP's where those differences vanish: with zero weights both integrate
//! `ÿ = α(β(g − y) − ẏ)` from the same (y₀, ẏ₀), and in the fine-step limit they agree
//! (`unforced_dmp_meets_movprims_dmp_in_the_fine_step_limit`). The f64 `reference` below
//! is a third, independent transcription of `ndp.md`'s formulas, used for the
//! finite-difference gradients and compared against movprim's exactly.

mod common;

use std::path::Path;

use algos::metrics::names;
use algos::ndp::{DmpIntegrator, NdpHead, NdpPolicy};
use algos::nn::Activation;
use algos::testing::PointMass;
use algos::testing::{infer_device, leaf, tensor2, to_f64_vec, train_device};
use algos::{
    AlgoConfig, IterationRecord, NdpConfig, PpoConfig, Task, Trainer, TrainerOptions, VecSink,
};
use common::*;
use envs::Controller;
use movprim::{NdpDmp, NdpDmpConfig};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Relative agreement of the f32 closed-form integration with the f64 recursion.
const F32_TOL: f64 = 2e-4;
/// Relative agreement of autodiff gradients (f32) with central differences (f64).
const GRAD_TOL: f64 = 2e-3;
/// Agreement of two f64 transcriptions of the same recursion (rounding only).
const F64_TOL: f64 = 1e-11;
/// Central-difference step on the f64 reference.
const FD_STEP: f64 = 1e-5;

const N: usize = 5;
const T: usize = 5;
const L: usize = 8;
const ALPHA: f64 = 25.0;
const AX: f64 = 1.0;

/// The specification's DMP, one sub-step at a time, in f64: positions and velocities at
/// the end of each environment step.
fn reference(y0: f64, z0: f64, g: f64, w: &[f64]) -> (Vec<f64>, Vec<f64>) {
    reference_with(L, y0, z0, g, w)
}

/// [`reference`] with `l` sub-steps per environment step.
fn reference_with(l: usize, y0: f64, z0: f64, g: f64, w: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let s = T * l;
    let dt = 1.0 / s as f64;
    let beta = ALPHA / 4.0;
    let c: Vec<f64> = (0..N)
        .map(|k| (-AX * k as f64 / (N as f64 - 1.0)).exp())
        .collect();
    let h: Vec<f64> = c
        .iter()
        .map(|ck| (N as f64).powf(1.5) / (ck * AX))
        .collect();
    let (mut x, mut y, mut z) = (1.0f64, y0, z0);
    let (mut ys, mut zs) = (Vec::new(), Vec::new());
    for j in 0..s {
        let psi: Vec<f64> = (0..N).map(|k| (-h[k] * (x - c[k]).powi(2)).exp()).collect();
        let f = psi.iter().zip(w).map(|(p, wk)| p * wk).sum::<f64>() / psi.iter().sum::<f64>()
            * x
            * (g - y0);
        let zdot = ALPHA * (beta * (g - y) - z) + f;
        y += z * dt;
        z += zdot * dt;
        x -= AX * x * dt;
        if (j + 1) % l == 0 {
            ys.push(y);
            zs.push(z);
        }
    }
    (ys, zs)
}

/// One test row: (y0, z0, g, w).
type Row = (f64, f64, f64, Vec<f64>);

/// Rows of test inputs.
fn rows() -> Vec<Row> {
    let f = |i: usize, s: f64| ((i * 7919 + 13) % 101) as f64 / 101.0 * 2.0 * s - s;
    (0..6)
        .map(|r| {
            (
                f(r, 1.5),
                f(r + 17, 3.0),
                f(r + 29, 2.0),
                (0..N).map(|k| f(r * N + k + 41, 60.0)).collect(),
            )
        })
        .collect()
}

fn inputs(device: &burn::tensor::Device) -> [burn::tensor::Tensor<2>; 4] {
    let rs = rows();
    let r = rs.len();
    let col =
        |sel: &dyn Fn(&Row) -> f64| tensor2(&rs.iter().map(sel).collect::<Vec<_>>(), r, 1, device);
    let w: Vec<f64> = rs.iter().flat_map(|x| x.3.clone()).collect();
    [
        col(&|x| x.0),
        col(&|x| x.1),
        col(&|x| x.2),
        tensor2(&w, r, N, device),
    ]
}

#[test]
fn in_network_dmp_equals_the_step_by_step_integrator() {
    let dev = infer_device();
    let integ = DmpIntegrator::new(N, T, L, ALPHA, AX);
    let [y0, z0, g, w] = inputs(&dev);
    let (y, z) = integ.integrate(y0, z0, g, w);
    let (y, z) = (to_f64_vec(&y), to_f64_vec(&z));
    let mut worst = 0.0f64;
    for (r, (y0, z0, g, w)) in rows().iter().enumerate() {
        let (ys, zs) = reference(*y0, *z0, *g, w);
        for t in 0..T {
            worst = worst.max((y[r * T + t] - ys[t]).abs() / ys[t].abs().max(1.0));
            worst = worst.max((z[r * T + t] - zs[t]).abs() / zs[t].abs().max(1.0));
        }
    }
    assert!(worst < F32_TOL, "largest relative error {worst:e}");
    // The forcing term matters in these rows: without it the result moves.
    let (ys0, _) = reference(rows()[0].0, rows()[0].1, rows()[0].2, &[0.0; N]);
    let (ys1, _) = reference(rows()[0].0, rows()[0].1, rows()[0].2, &rows()[0].3);
    assert!((ys0[T - 1] - ys1[T - 1]).abs() > 100.0 * F32_TOL);
}

/// Random parameter sets per integrator setting in the movprim cross-check.
const CROSS_ROWS: usize = 16;

/// `DmpIntegrator` (f32, closed form) against `movprim::NdpDmp` (f64, step by step) for
/// random goals, weights and initial states, under NDP's settings and three others.
#[test]
fn in_network_dmp_equals_movprims_ndp_dmp() {
    let dev = infer_device();
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    // (N, T, l, α, a_x): NDP's own, then other sizes, stiffness and phase decay.
    let settings = [
        (N, T, L, ALPHA, AX),
        (3, 4, 3, 15.0, 2.0),
        (7, 6, 10, 25.0, 0.5),
        (5, 1, 40, 40.0, 1.0),
    ];
    let mut worst = 0.0f64;
    let mut worst_setting = 0;
    for (si, &(n, t_steps, l, alpha, ax)) in settings.iter().enumerate() {
        let integ = DmpIntegrator::new(n, t_steps, l, alpha, ax);
        let dmp = NdpDmp::new(NdpDmpConfig {
            num_basis: n,
            segment_steps: t_steps,
            substeps: l,
            alpha,
            alpha_phase: ax,
            segment_duration: 1.0,
        })
        .unwrap();
        let mut draw = |len: usize, s: f64| -> Vec<f64> {
            (0..len).map(|_| rng.random_range(-s..s)).collect()
        };
        let y0 = draw(CROSS_ROWS, 1.5);
        let z0 = draw(CROSS_ROWS, 3.0);
        let goal: Vec<f64> = y0
            .iter()
            .zip(draw(CROSS_ROWS, 2.0))
            .map(|(y, dg)| y + dg)
            .collect();
        let w = draw(CROSS_ROWS * n, 100.0);
        // movprim treats the rows as the DoFs of one call: [T, rows] time-major.
        let (pos, vel) = dmp.integrate(&y0, &z0, &goal, &w).unwrap();
        let col = |v: &[f64]| tensor2(v, CROSS_ROWS, 1, &dev);
        let (y, z) = integ.integrate(
            col(&y0),
            col(&z0),
            col(&goal),
            tensor2(&w, CROSS_ROWS, n, &dev),
        );
        let (y, z) = (to_f64_vec(&y), to_f64_vec(&z));
        for r in 0..CROSS_ROWS {
            for t in 0..t_steps {
                let (py, pz) = (pos[t * CROSS_ROWS + r], vel[t * CROSS_ROWS + r]);
                let e = ((y[r * t_steps + t] - py).abs() / py.abs().max(1.0))
                    .max((z[r * t_steps + t] - pz).abs() / pz.abs().max(1.0));
                if e > worst {
                    (worst, worst_setting) = (e, si);
                }
            }
        }
    }
    assert!(
        worst < F32_TOL,
        "largest relative error {worst:e} (setting {:?})",
        settings[worst_setting]
    );
}

/// The policy's desired states (network goal offsets and weights, the goal g = y₀ + Δg,
/// velocities converted by the segment's duration) are movprim's NDP DMP with
/// `segment_duration` = T·Δt_env run on the same network outputs.
#[test]
fn policy_desired_states_are_movprims_ndp_dmp() {
    let dev = infer_device();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (obs_dim, dof, batch, env_dt) = (3, 2, 4, 0.02);
    // A large weight scale so that the untrained network's outputs move the DMP.
    let policy = NdpPolicy::new(
        obs_dim,
        dof,
        N,
        &[16],
        Activation::Tanh,
        0.5,
        2000.0,
        &mut rng,
        &dev,
    );
    let head = NdpHead::new(
        DmpIntegrator::new(N, T, L, ALPHA, AX),
        Controller::EndEffectorDelta {
            dof,
            gain: 1.0,
            pass_through: 0,
        },
        env_dt,
    );
    let obs: Vec<f64> = (0..batch * obs_dim)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let rows = batch * dof;
    let pos0: Vec<f64> = (0..rows).map(|_| rng.random_range(-1.0..1.0)).collect();
    let vel0: Vec<f64> = (0..rows).map(|_| rng.random_range(-5.0..5.0)).collect();
    let obs_t = tensor2(&obs, batch, obs_dim, &dev);
    let (y, v) = head.desired(&policy, obs_t.clone(), &pos0, &vel0);
    let (y, v) = (to_f64_vec(&y), to_f64_vec(&v));
    let (dg, w) = policy.dmp_params(obs_t);
    let (dg, w) = (to_f64_vec(&dg), to_f64_vec(&w));
    let goal: Vec<f64> = pos0.iter().zip(&dg).map(|(p, d)| p + d).collect();
    let dmp = NdpDmp::new(NdpDmpConfig {
        num_basis: N,
        segment_steps: T,
        substeps: L,
        alpha: ALPHA,
        alpha_phase: AX,
        segment_duration: T as f64 * env_dt,
    })
    .unwrap();
    let (pos, vel) = dmp.integrate(&pos0, &vel0, &goal, &w).unwrap();
    let mut worst = 0.0f64;
    for r in 0..rows {
        for t in 0..T {
            let (py, pv) = (pos[t * rows + r], vel[t * rows + r]);
            worst = worst.max((y[r * T + t] - py).abs() / py.abs().max(1.0));
            worst = worst.max((v[r * T + t] - pv).abs() / pv.abs().max(1.0));
        }
    }
    assert!(worst < F32_TOL, "largest relative error {worst:e}");
    // The network's weights matter at this scale.
    let (unforced, _) = dmp
        .integrate(&pos0, &vel0, &goal, &vec![0.0; rows * N])
        .unwrap();
    let moved = pos
        .iter()
        .zip(&unforced)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        moved > 100.0 * F32_TOL,
        "forcing moved the DMP by only {moved:e}"
    );
}

/// The head's mean actions are the task's controller before its clip, entry by entry:
/// proportional-derivative on tracked entries, the desired value itself on a
/// pass-through entry (Meta-World's gripper).
#[test]
fn mean_actions_follow_the_controller_including_pass_through_entries() {
    let dev = infer_device();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (dof, batch) = (3, 2);
    let rows = batch * dof;
    let controller = Controller::EndEffectorDelta {
        dof,
        gain: 2.0,
        pass_through: 1,
    };
    let head = NdpHead::new(
        DmpIntegrator::new(N, T, L, ALPHA, AX),
        controller.clone(),
        0.02,
    );
    let draw = |rng: &mut ChaCha8Rng| -> Vec<f64> {
        (0..rows * T).map(|_| rng.random_range(-0.2..0.2)).collect()
    };
    let (des_pos, des_vel, pos, vel) = (
        draw(&mut rng),
        draw(&mut rng),
        draw(&mut rng),
        draw(&mut rng),
    );
    let mean = to_f64_vec(&head.mean_actions(
        tensor2(&des_pos, rows, T, &dev),
        tensor2(&des_vel, rows, T, &dev),
        &pos,
        &vel,
    ));
    let mut worst = 0.0f64;
    for r in 0..rows {
        for t in 0..T {
            let at = |x: &[f64]| -> Vec<f64> {
                let b = r / dof;
                (0..dof).map(|d| x[(b * dof + d) * T + t]).collect()
            };
            let mut a = vec![0.0; dof];
            controller.apply(&at(&des_pos), &at(&des_vel), &at(&pos), &at(&vel), &mut a);
            worst = worst.max((mean[r * T + t] - a[r % dof]).abs());
        }
    }
    assert!(worst < F32_TOL, "largest difference {worst:e}");
    // The pass-through entry ignores the measured state.
    let r = dof - 1;
    assert!((mean[r * T] - des_pos[r * T]).abs() < F32_TOL);
}

/// The test's own f64 transcription of `ndp.md` and movprim's agree to rounding, so the
/// gradient check below (against `reference`) is also a check against movprim's DMP.
#[test]
fn reference_integrator_is_movprims_ndp_dmp() {
    let dmp = NdpDmpConfig {
        num_basis: N,
        segment_steps: T,
        substeps: L,
        alpha: ALPHA,
        alpha_phase: AX,
        segment_duration: 1.0,
    }
    .build()
    .unwrap();
    let mut worst = 0.0f64;
    for (y0, z0, g, w) in rows() {
        let (ys, zs) = reference(y0, z0, g, &w);
        let (pos, vel) = dmp.integrate(&[y0], &[z0], &[g], &w).unwrap();
        for t in 0..T {
            worst = worst.max((pos[t] - ys[t]).abs() / ys[t].abs().max(1.0));
            worst = worst.max((vel[t] - zs[t]).abs() / zs[t].abs().max(1.0));
        }
    }
    assert!(worst < F64_TOL, "largest relative difference {worst:e}");
}

/// Sub-steps per environment step of the fine-step comparison (dt = 1e-5).
const FINE_L: usize = 20_000;
/// Agreement of the two first-order integrators at dt = 1e-5, relative to the motion's
/// scale (measured 1.3e-5; both errors are O(dt)).
const FINE_TOL: f64 = 1e-4;

#[test]
fn unforced_dmp_meets_movprims_dmp_in_the_fine_step_limit() {
    use movprim::{DmpConfig, MpCommon, MpConfig};
    let steps = T * FINE_L;
    let dt = 1.0 / steps as f64;
    let mp = MpConfig::Dmp(DmpConfig {
        common: MpCommon {
            num_dof: 1,
            num_basis: N,
            tau: Some(1.0),
            duration: 1.0,
            dt,
            ..MpCommon::dmp()
        },
        alpha: ALPHA,
        ..DmpConfig::default()
    })
    .build()
    .unwrap();
    let times: Vec<f64> = (1..=steps).map(|i| i as f64 * dt).collect();
    let mut worst = 0.0f64;
    for (y0, z0, g) in [(0.3, -1.2, 1.7), (-0.5, 2.0, -1.0), (1.0, 0.0, 1.5)] {
        let mut params = vec![0.0; mp.num_params()];
        *params.last_mut().unwrap() = g;
        let (mut pos, mut vel) = (vec![0.0; steps], vec![0.0; steps]);
        mp.trajectory_into(&params, 0.0, &[y0], &[z0], &times, &mut pos, &mut vel)
            .unwrap();
        let (ys, zs) = reference_with(FINE_L, y0, z0, g, &[0.0; N]);
        let scale = (g - y0).abs().max(z0.abs()).max(1.0);
        for t in 0..T {
            let i = (t + 1) * FINE_L - 1;
            worst = worst.max((pos[i] - ys[t]).abs() / scale);
            worst = worst.max((vel[i] - zs[t]).abs() / (ALPHA * scale));
        }
    }
    assert!(worst < FINE_TOL, "largest relative difference {worst:e}");
}

#[test]
fn integration_gradients_match_finite_differences() {
    let dev = train_device();
    let integ = DmpIntegrator::new(N, T, L, ALPHA, AX);
    let [y0, z0, g, w] = inputs(&dev).map(leaf);
    let rs = rows();
    let r = rs.len();
    // loss = Σ a_rt y_rt + Σ b_rt z_rt with fixed coefficients.
    let a: Vec<f64> = (0..r * T)
        .map(|i| ((i * 31) % 7) as f64 / 7.0 - 0.4)
        .collect();
    let b: Vec<f64> = (0..r * T)
        .map(|i| ((i * 17) % 5) as f64 / 50.0 - 0.03)
        .collect();
    let (y, z) = integ.integrate(y0.clone(), z0.clone(), g.clone(), w.clone());
    let loss = (y * tensor2(&a, r, T, &dev)).sum() + (z * tensor2(&b, r, T, &dev)).sum();
    let grads = loss.backward();
    let grad = |t: &burn::tensor::Tensor<2>| to_f64_vec(&t.grad(&grads).expect("gradient"));
    let (gy0, gz0, gg, gw) = (grad(&y0), grad(&z0), grad(&g), grad(&w));
    let ref_loss = |r_idx: usize, p: &Row| {
        let (ys, zs) = reference(p.0, p.1, p.2, &p.3);
        (0..T)
            .map(|t| a[r_idx * T + t] * ys[t] + b[r_idx * T + t] * zs[t])
            .sum::<f64>()
    };
    let mut worst = 0.0f64;
    let mut check = |analytic: f64, r_idx: usize, bump: &dyn Fn(&mut Row, f64)| {
        let (mut plus, mut minus) = (rs[r_idx].clone(), rs[r_idx].clone());
        bump(&mut plus, FD_STEP);
        bump(&mut minus, -FD_STEP);
        let fd = (ref_loss(r_idx, &plus) - ref_loss(r_idx, &minus)) / (2.0 * FD_STEP);
        worst = worst.max((analytic - fd).abs() / fd.abs().max(1.0));
    };
    for ri in 0..r {
        check(gy0[ri], ri, &|p, h| p.0 += h);
        check(gz0[ri], ri, &|p, h| p.1 += h);
        check(gg[ri], ri, &|p, h| p.2 += h);
        for k in 0..N {
            check(gw[ri * N + k], ri, &|p, h| p.3[k] += h);
        }
    }
    assert!(
        worst < GRAD_TOL,
        "largest relative gradient error {worst:e}"
    );
}

/// The point-mass settings of the PPO test with a weight scale suited to its unit-sized
/// workspace.
fn point_mass_ndp() -> NdpConfig {
    NdpConfig {
        ppo: point_mass_ppo(),
        weight_scale: 1.0,
        ..NdpConfig::default()
    }
}

const EVAL_EPISODES: usize = 64;
const EVAL_SEED: u64 = 99;
/// Iterations of the learning test (1280 steps each). NDP needs more than PPO's 30
/// here: one advantage per 5-step segment carries the noise of all its actions.
const LEARN_ITERATIONS: u64 = 130;
/// The mean policy's return (negative summed distance) must shrink to this fraction.
const LEARN_RATIO: f64 = 0.5;

#[test]
fn ndp_learns_to_reach_the_goal() {
    let cfg = point_mass_ndp();
    let task = Task::Step(Box::new(PointMass::new(cfg.ppo.num_envs)));
    let mut t = Trainer::new(AlgoConfig::Ndp(cfg), task, 1, TrainerOptions::default()).unwrap();
    let before = t.eval_mean_policy(EVAL_EPISODES, EVAL_SEED).unwrap();
    let mut sink = VecSink::default();
    t.run_until(LEARN_ITERATIONS, &mut sink).unwrap();
    let after = t.eval_mean_policy(EVAL_EPISODES, EVAL_SEED).unwrap();
    let first = sink.records[0].get(names::MEAN_RETURN).unwrap();
    let last = sink
        .records
        .last()
        .unwrap()
        .get(names::MEAN_RETURN)
        .unwrap();
    eprintln!(
        "eval return {:.3} -> {:.3} (success {:.2} -> {:.2}), training return {first:.3} -> {last:.3}",
        before.mean_return, after.mean_return, before.success_rate, after.success_rate
    );
    assert_eq!(before.episodes, EVAL_EPISODES);
    assert!(
        after.mean_return > LEARN_RATIO * before.mean_return,
        "mean-policy return {} did not reach {LEARN_RATIO} × the initial {}",
        after.mean_return,
        before.mean_return
    );
}

const SMOKE_ITERATIONS: u64 = 3;
/// Environment copies of the MuJoCo smoke runs (one full episode each per iteration).
const SMOKE_COPIES: usize = 2;

fn smoke_config(horizon: usize, weight_scale: f64) -> AlgoConfig {
    AlgoConfig::Ndp(NdpConfig {
        ppo: PpoConfig {
            number_samples: SMOKE_COPIES * horizon,
            num_envs: SMOKE_COPIES,
            number_minibatches: 4,
            epochs: 2,
            epochs_critic: 2,
            hidden_layers_policy: vec![32, 32],
            hidden_layers_critic: vec![32, 32],
            ..PpoConfig::default()
        },
        weight_scale,
        ..NdpConfig::default()
    })
}

fn smoke_task(name: &str) -> Task {
    Task::Step(envs::make_vec_env(name, SMOKE_COPIES).expect("MuJoCo step-based task"))
}

fn options(dir: Option<&Path>, every: u64) -> TrainerOptions {
    TrainerOptions {
        checkpoint_dir: dir.map(Path::to_path_buf),
        checkpoint_every: every,
    }
}

fn run(cfg: &AlgoConfig, task: &str, opts: TrainerOptions, until: u64) -> Vec<IterationRecord> {
    let mut t = Trainer::new(cfg.clone(), smoke_task(task), 7, opts).unwrap();
    let mut sink = VecSink::default();
    t.run_until(until, &mut sink).unwrap();
    sink.records
}

fn smoke(task: &str, horizon: usize, weight_scale: f64) {
    let cfg = smoke_config(horizon, weight_scale);
    let a = run(&cfg, task, options(None, 0), SMOKE_ITERATIONS);
    assert_eq!(a.len(), SMOKE_ITERATIONS as usize);
    for r in &a {
        assert_eq!(r.algorithm, "ndp");
        for (name, v) in &r.entries {
            assert!(
                v.is_finite(),
                "{task} iteration {}: {name} = {v}",
                r.iteration
            );
        }
        assert_eq!(r.get(names::EPISODE_LENGTH).unwrap(), horizon as f64);
    }
    assert_eq!(
        a.last().unwrap().get(names::ENV_STEPS).unwrap() as usize,
        SMOKE_ITERATIONS as usize * SMOKE_COPIES * horizon
    );
    // Same seed → the same metrics, bit for bit.
    let b = run(&cfg, task, options(None, 0), SMOKE_ITERATIONS);
    assert_same_curve(&a, &b);
    // Interrupted after iteration 2 and resumed in a new trainer → the same curve.
    let dir = temp_dir(&format!("ndp-resume-{task}"));
    let head = run(&cfg, task, options(Some(&dir), 2), 2);
    let mut t = Trainer::resume(cfg.clone(), smoke_task(task), 7, options(Some(&dir), 2)).unwrap();
    assert_eq!(t.iteration(), 2);
    let mut sink = VecSink::default();
    t.run_until(SMOKE_ITERATIONS, &mut sink).unwrap();
    let resumed: Vec<IterationRecord> = head.into_iter().chain(sink.records).collect();
    assert_same_curve(&a, &resumed);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn smoke_reacher5d_dense() {
    smoke("reacher5d_dense", 200, 20.0);
}

#[test]
fn smoke_box_pushing_dense() {
    smoke("box_pushing_dense", 100, 10.0);
}

#[test]
fn a_task_without_a_controller_is_refused() {
    struct Plain(PointMass);
    impl envs::VecEnv for Plain {
        fn spec(&self) -> &envs::StepSpec {
            self.0.spec()
        }
        fn num_envs(&self) -> usize {
            self.0.num_envs()
        }
        fn reset_all(&mut self, seed: u64, obs: &mut [f64]) -> Result<(), envs::EnvError> {
            self.0.reset_all(seed, obs)
        }
        fn step_all(
            &mut self,
            a: &[f64],
            o: &mut [f64],
            f: &mut [f64],
            out: &mut [envs::StepOutcome],
        ) -> Result<(), envs::EnvError> {
            self.0.step_all(a, o, f, out)
        }
    }
    let cfg = point_mass_ndp();
    let task = Task::Step(Box::new(Plain(PointMass::new(cfg.ppo.num_envs))));
    let err = Trainer::new(AlgoConfig::Ndp(cfg), task, 1, TrainerOptions::default())
        .err()
        .expect("refused");
    assert!(
        matches!(err, algos::AlgoError::WrongTaskKind { .. }),
        "{err}"
    );
}
