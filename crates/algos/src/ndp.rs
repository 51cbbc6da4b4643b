//! Neural Dynamic Policies (NDP, Bahl et al. 2020): step-based PPO whose policy network
//! outputs the goal and weights of a DMP that is integrated inside the network.
//!
//! The policy, per environment copy:
//! - At the start of a segment (every T = `segment_steps` steps, and at every episode
//!   start) the MLP maps the normalised observation to, per controlled degree of freedom
//!   d, a goal offset Δg_d and N weights w_d, all multiplied by `weight_scale`; the goal
//!   is g = y₀ + Δg (so that the untrained network, whose outputs are near zero, holds the
//!   current position).
//! - The DMP of `ndp.md` is integrated by explicit Euler over the segment, τ = 1, with
//!   l = `substeps` sub-steps per environment step (dt = 1/(T·l)); y₀, ẏ₀ are the
//!   controlled DoFs' current position and velocity. The DMP's time unit is one segment,
//!   so velocities convert with the segment's duration D = T·Δt_env: z₀ = ẏ₀·D and the
//!   desired velocity is z/D.
//! - The mean action of step t of the segment is the task's tracking controller
//!   ([`envs::Controller`], joint PD with the black-box gains) applied to the DMP's state
//!   at the end of that step, (y(t+1), z(t+1)/D), and the current controlled state
//!   (q_t, q̇_t): μ_t = P (y − q_t) + D_g (z/D − q̇_t) (for a pass-through entry of the
//!   controller, such as Meta-World's gripper command, μ_t = y). The controller's clip to [−1, 1] is
//!   left to the task (every task clips its actions), so the mean stays differentiable.
//!   Actions are μ_t + σ ε with a learned state-independent σ.
//!
//! The integration is linear in (y₀, z₀, g, forcing), so the Euler recursion over the
//! T·l sub-steps is evaluated in closed form: the transition matrix powers of the Euler
//! step and the phase-dependent forcing basis are precomputed in f64 on the host, and the
//! network side is three matrix products. This is the same map as running the recursion
//! step by step (the tests compare it against an f64 step-by-step integrator), with
//! gradients reaching g, w, y₀ and z₀.
//!
//! Training is PPO ([`crate::ppo`]'s normalisers, critic fit, GAE discounting, clipping,
//! Adam, learning-rate decay, checkpoints) with the segment as the unit of decision:
//! - A stored action is scored by re-running the network and the integration from the
//!   observation and controlled state at the start of its segment and taking the mean at
//!   its own step index, with the controlled state stored for that step (the consistent
//!   way of `ndp.md`).
//! - The critic reads the segment's start observation. GAE runs over environment steps
//!   with values only at segment starts: a segment s of L_s steps has the discounted
//!   reward R_s = Σ_j γʲ r_j (plus γ^{L_s} V(o_T) at a time-limit truncation),
//!   δ_s = R_s + γ^{L_s} V(o_{s+1}) (1 − d_s) − V(o_s) and
//!   A_s = δ_s + (γ^{L_s} λ) (1 − d_s) A_{s+1} (λ = 1 inside a segment, where no value
//!   exists); every step of the segment gets A_s, value targets are A_s + V(o_s).
//!   Advantages are normalised over the steps.
//! - Minibatches are shuffled segments (`number_minibatches` chunks), the loss averaged
//!   over their steps; the gradient is summed over [`crate::shard::SHARDS`] segment
//!   shards computed in parallel, as PPO's.

use std::time::Instant;

use burn::tensor::{Device, Tensor};
use envs::{Controller, StepOutcome, VecEnv};
use rand::Rng;

use crate::common::{
    check_params, check_value, explained_variance, gather_rows, inference_copy,
    normalize_advantages, secs,
};
use crate::config::NdpConfig;
use crate::error::{AlgoError, Result};
use crate::metrics::{EpisodeStats, EvalResult, IterationRecord, names};
use crate::nn::{Activation, Mlp, Parameters};
use crate::normalize::{RewardScaler, RunningMeanStd};
use crate::optim::Adam;
use crate::policy::{Critic, MIN_STD, POLICY_OUTPUT_GAIN, softplus_inv};
use crate::ppo::{check_step_env, eval_rounds, fit_critic};
use crate::rng::{Stream, derive_seed, fill_standard_normal, permutation, stream_rng};
use crate::shard::{SHARDS, sharded_gradients};
use crate::tensor::{leaf, tensor2, to_f64_vec, train_device};

/// Name of the algorithm in records and checkpoints.
pub const NAME: &str = "ndp";

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// The in-network DMP of `ndp.md` for one segment, with its constants precomputed.
///
/// Rows of the tensors are independent one-dimensional DMPs (a batch × DoF flattened);
/// the DMP time unit is one segment (τ = 1), `dt = 1/(T·l)`.
#[derive(Clone, Debug)]
pub struct DmpIntegrator {
    num_basis: usize,
    segment_steps: usize,
    substeps: usize,
    alpha: f64,
    alpha_phase: f64,
    /// `Φ[k, j] = ψ_k(x_j) x_j / Σ_i ψ_i(x_j)`, `[N, S]` row-major (S = T·l sub-steps).
    forcing: Vec<f64>,
    /// Response of y (first T columns) and z (last T) at the step ends to a unit input
    /// u_m at sub-step m, `[S, 2T]`.
    input_response: Vec<f64>,
    /// Response of (y, z) at the step ends to y₀ (row 0) and z₀ (row 1), `[2, 2T]`.
    initial_response: Vec<f64>,
}

impl DmpIntegrator {
    /// The integrator for `num_basis` basis functions, `segment_steps` environment steps
    /// of `substeps` Euler sub-steps each, spring constant `alpha` (β = α/4) and phase
    /// decay `alpha_phase`.
    pub fn new(
        num_basis: usize,
        segment_steps: usize,
        substeps: usize,
        alpha: f64,
        alpha_phase: f64,
    ) -> Self {
        let (n, t_steps) = (num_basis, segment_steps);
        let s = segment_steps * substeps;
        let dt = 1.0 / s as f64;
        let centres: Vec<f64> = (0..n)
            .map(|k| (-alpha_phase * k as f64 / (n as f64 - 1.0)).exp())
            .collect();
        let widths: Vec<f64> = centres
            .iter()
            .map(|c| (n as f64).powf(1.5) / (c * alpha_phase))
            .collect();
        let mut forcing = vec![0.0; n * s];
        let mut x = 1.0;
        for j in 0..s {
            let psi: Vec<f64> = (0..n)
                .map(|k| (-widths[k] * (x - centres[k]).powi(2)).exp())
                .collect();
            let total: f64 = psi.iter().sum();
            for k in 0..n {
                forcing[k * s + j] = psi[k] * x / total;
            }
            x -= alpha_phase * x * dt;
        }
        // Euler step s_{j+1} = A s_j + (0, u_j) on s = (y, z):
        // y += z dt, z += (α(β(g − y) − z) + f) dt, with the goal and forcing in u.
        let beta = alpha / 4.0;
        let a = [[1.0, dt], [-alpha * beta * dt, 1.0 - alpha * dt]];
        let mul = |p: [[f64; 2]; 2], q: [[f64; 2]; 2]| {
            let mut r = [[0.0; 2]; 2];
            for i in 0..2 {
                for k in 0..2 {
                    r[i][k] = p[i][0] * q[0][k] + p[i][1] * q[1][k];
                }
            }
            r
        };
        // powers[p] = A^p for p = 0..=S.
        let mut powers = vec![[[1.0, 0.0], [0.0, 1.0]]];
        for p in 0..s {
            powers.push(mul(powers[p], a));
        }
        let mut input_response = vec![0.0; s * 2 * t_steps];
        let mut initial_response = vec![0.0; 2 * 2 * t_steps];
        for t in 0..t_steps {
            let end = (t + 1) * substeps;
            let pw = powers[end];
            initial_response[t] = pw[0][0];
            initial_response[2 * t_steps + t] = pw[0][1];
            initial_response[t_steps + t] = pw[1][0];
            initial_response[2 * t_steps + t_steps + t] = pw[1][1];
            for m in 0..end {
                let p = powers[end - 1 - m];
                input_response[m * 2 * t_steps + t] = p[0][1];
                input_response[m * 2 * t_steps + t_steps + t] = p[1][1];
            }
        }
        Self {
            num_basis,
            segment_steps,
            substeps,
            alpha,
            alpha_phase,
            forcing,
            input_response,
            initial_response,
        }
    }

    /// Basis functions per DoF, N.
    pub fn num_basis(&self) -> usize {
        self.num_basis
    }

    /// Environment steps per segment, T.
    pub fn segment_steps(&self) -> usize {
        self.segment_steps
    }

    /// Euler sub-steps per environment step, l.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Spring constant α (β = α/4).
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// Phase decay a_x.
    pub fn alpha_phase(&self) -> f64 {
        self.alpha_phase
    }

    /// Integrates one segment for every row: `y0`, `z0`, `goal` are `[R, 1]`, `weights`
    /// `[R, N]`; returns the positions and velocities (DMP time units) at the end of each
    /// of the T environment steps, `([R, T], [R, T])`. Differentiable in every input.
    pub fn integrate(
        &self,
        y0: Tensor<2>,
        z0: Tensor<2>,
        goal: Tensor<2>,
        weights: Tensor<2>,
    ) -> (Tensor<2>, Tensor<2>) {
        let device = weights.device();
        let (n, t) = (self.num_basis, self.segment_steps);
        let s = t * self.substeps;
        let dt = 1.0 / s as f64;
        let beta = self.alpha / 4.0;
        let phi = tensor2(&self.forcing, n, s, &device);
        let input = tensor2(&self.input_response, s, 2 * t, &device);
        let init = tensor2(&self.initial_response, 2, 2 * t, &device);
        // u_j = dt (αβ g + (w · Φ_j)(g − y₀)), [R, S].
        let amplitude = goal.clone() - y0.clone();
        let u =
            (weights.matmul(phi) * amplitude + goal.mul_scalar(self.alpha * beta)).mul_scalar(dt);
        let both = u.matmul(input) + Tensor::cat(vec![y0, z0], 1).matmul(init);
        let rows = both.dims()[0];
        (
            both.clone().slice([0..rows, 0..t]),
            both.slice([0..rows, t..2 * t]),
        )
    }
}

/// The NDP policy: the MLP that outputs DMP parameters, and the action noise.
#[derive(Clone, Debug)]
pub struct NdpPolicy {
    net: Mlp,
    cov: Tensor<2>,
    shift: f64,
    dof: usize,
    num_basis: usize,
    weight_scale: f64,
}

impl NdpPolicy {
    /// A fresh policy: MLP `obs_dim → hidden → dof·(N + 1)` (output layer orthogonal with
    /// gain 0.01), standard deviation exactly `initial_std` for every DoF.
    #[allow(clippy::too_many_arguments)]
    pub fn new<R: Rng + ?Sized>(
        obs_dim: usize,
        dof: usize,
        num_basis: usize,
        hidden: &[usize],
        activation: Activation,
        initial_std: f64,
        weight_scale: f64,
        rng: &mut R,
        device: &Device,
    ) -> Self {
        let net = Mlp::new(
            obs_dim,
            hidden,
            dof * (num_basis + 1),
            activation,
            POLICY_OUTPUT_GAIN,
            rng,
            device,
        );
        Self {
            net,
            cov: leaf(tensor2(&vec![0.0; dof], 1, dof, device)),
            shift: softplus_inv(initial_std - MIN_STD),
            dof,
            num_basis,
            weight_scale,
        }
    }

    /// Controlled degrees of freedom (= action size).
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Goal offsets `[B·dof, 1]` and weights `[B·dof, N]` (both scaled) for a `[B, obs]`
    /// batch; row `b·dof + d` is DoF d of input b.
    pub fn dmp_params(&self, obs: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let b = obs.dims()[0];
        let (d, n) = (self.dof, self.num_basis);
        let out = self.net.forward(obs).mul_scalar(self.weight_scale);
        let goal = out.clone().slice([0..b, 0..d]).reshape([b * d, 1]);
        let weights = out.slice([0..b, d..d * (n + 1)]).reshape([b * d, n]);
        (goal, weights)
    }

    /// Standard deviations of the action noise, `[1, dof]`.
    pub fn std(&self) -> Tensor<2> {
        burn::tensor::activation::softplus(self.cov.clone().add_scalar(self.shift), 1.0)
            .add_scalar(MIN_STD)
    }
}

impl Parameters for NdpPolicy {
    fn visit(&self, f: &mut dyn FnMut(&str, &Tensor<2>)) {
        self.net.visit_prefixed("policy.mean", f);
        f("policy.cov", &self.cov);
    }
    fn visit_mut(&mut self, f: &mut dyn FnMut(&str, &mut Tensor<2>)) {
        self.net.visit_prefixed_mut("policy.mean", f);
        f("policy.cov", &mut self.cov);
    }
}

/// The policy's desired states and mean actions for a batch of segments.
#[derive(Clone, Debug)]
pub struct NdpHead {
    integrator: DmpIntegrator,
    controller: Controller,
    /// Seconds of one segment, T·Δt_env: converts velocities to DMP time.
    segment_seconds: f64,
}

impl NdpHead {
    /// The head for a task's controller and control period `dt` (seconds).
    pub fn new(integrator: DmpIntegrator, controller: Controller, dt: f64) -> Self {
        let segment_seconds = integrator.segment_steps as f64 * dt;
        Self {
            integrator,
            controller,
            segment_seconds,
        }
    }

    /// The integrator.
    pub fn integrator(&self) -> &DmpIntegrator {
        &self.integrator
    }

    /// Desired positions and velocities (seconds) at the end of each step of the
    /// segments: `obs` `[B, obs]`, `pos0`/`vel0` the controlled state at the segment start
    /// `[B·dof]`; returns `([B·dof, T], [B·dof, T])`.
    pub fn desired(
        &self,
        policy: &NdpPolicy,
        obs: Tensor<2>,
        pos0: &[f64],
        vel0: &[f64],
    ) -> (Tensor<2>, Tensor<2>) {
        let device = obs.device();
        let rows = pos0.len();
        let y0 = tensor2(pos0, rows, 1, &device);
        let z0: Vec<f64> = vel0.iter().map(|v| v * self.segment_seconds).collect();
        let z0 = tensor2(&z0, rows, 1, &device);
        let (dg, w) = policy.dmp_params(obs);
        let goal = y0.clone() + dg;
        let (y, z) = self.integrator.integrate(y0, z0, goal, w);
        (y, z.div_scalar(self.segment_seconds))
    }

    /// Mean actions `[B·dof, T]` from desired states `[B·dof, T]` and the controlled
    /// state at each step, `pos`/`vel` `[B·dof, T]` row-major: the controller before its
    /// clip.
    pub fn mean_actions(
        &self,
        des_pos: Tensor<2>,
        des_vel: Tensor<2>,
        pos: &[f64],
        vel: &[f64],
    ) -> Tensor<2> {
        let device = des_pos.device();
        let [rows, t] = des_pos.dims();
        let dof = self.controller.num_dof();
        let (p, d): (Vec<f64>, Vec<f64>) =
            (0..rows).map(|r| self.controller.gains_of(r % dof)).unzip();
        // The measured state enters with the controller's feedback weight (0 for a
        // pass-through entry such as Meta-World's gripper command).
        let weighted = |x: &[f64]| -> Vec<f64> {
            x.iter()
                .enumerate()
                .map(|(i, v)| self.controller.feedback_of((i / t) % dof) * v)
                .collect()
        };
        let p = tensor2(&p, rows, 1, &device);
        let d = tensor2(&d, rows, 1, &device);
        let q = tensor2(&weighted(pos), rows, t, &device);
        let qd = tensor2(&weighted(vel), rows, t, &device);
        (des_pos - q) * p + (des_vel - qd) * d
    }
}

/// NDP's complete training state.
#[derive(Clone, Debug)]
pub struct Ndp {
    cfg: NdpConfig,
    seed: u64,
    obs_dim: usize,
    act_dim: usize,
    head: NdpHead,
    policy: NdpPolicy,
    critic: Critic,
    policy_opt: Adam,
    critic_opt: Adam,
    obs_norm: RunningMeanStd,
    reward_scaler: RewardScaler,
    iteration: u64,
    env_steps: u64,
    episodes: u64,
}

/// The segments of one rollout, in the order they started.
#[derive(Default)]
struct Segments {
    /// Normalised start observations, `[S, obs]`.
    obs: Vec<f64>,
    /// Controlled position and velocity at the start, `[S·dof]` each.
    pos0: Vec<f64>,
    vel0: Vec<f64>,
    /// Controlled state and action of each step, `[S·dof, T]` (zero-padded).
    pos: Vec<f64>,
    vel: Vec<f64>,
    actions: Vec<f64>,
    /// Steps taken, ≤ T.
    len: Vec<usize>,
    /// Discounted (scaled) reward sum over the segment.
    reward: Vec<f64>,
    /// The episode ended at the segment's last step.
    done: Vec<bool>,
    /// Environment copy of each segment.
    copy: Vec<usize>,
    /// (segment, normalised final observation) of each time-limit truncation.
    truncations: Vec<(usize, Vec<f64>)>,
}

impl Segments {
    fn count(&self) -> usize {
        self.len.len()
    }

    /// Per-step validity mask `[S, T]`.
    fn mask(&self, t: usize) -> Vec<f64> {
        let mut m = vec![0.0; self.count() * t];
        for (s, &l) in self.len.iter().enumerate() {
            for j in 0..l {
                m[s * t + j] = 1.0;
            }
        }
        m
    }
}

/// Per-copy state of an acting policy: the segment's desired states and the step index.
struct Acting {
    /// Desired positions and velocities of the running segment, `[N][dof·T]`.
    des_pos: Vec<Vec<f64>>,
    des_vel: Vec<Vec<f64>>,
    /// Step within the segment; `None` = the next step starts a segment.
    step: Vec<Option<usize>>,
}

impl Acting {
    fn new(n: usize) -> Self {
        Self {
            des_pos: vec![Vec::new(); n],
            des_vel: vec![Vec::new(); n],
            step: vec![None; n],
        }
    }
}

impl Ndp {
    /// A fresh learner for a task with `obs_dim` observations and `act_dim` actions,
    /// acting through `controller` (which must control `act_dim` DoFs) with control
    /// period `dt` seconds.
    pub fn new(
        cfg: NdpConfig,
        obs_dim: usize,
        act_dim: usize,
        controller: Controller,
        dt: f64,
        seed: u64,
    ) -> Result<Self> {
        cfg.validate()?;
        if controller.num_dof() != act_dim {
            return Err(AlgoError::DimensionMismatch {
                what: "controlled degrees of freedom (NDP needs one per action)",
                expected: act_dim,
                got: controller.num_dof(),
            });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(AlgoError::InvalidConfig {
                field: "dt",
                reason: format!("the control period must be positive, got {dt}"),
            });
        }
        let device = train_device();
        let mut rng = stream_rng(seed, 0, 0, Stream::Init);
        let p = &cfg.ppo;
        let policy = NdpPolicy::new(
            obs_dim,
            act_dim,
            cfg.num_basis,
            &p.hidden_layers_policy,
            p.hidden_activation,
            p.initial_std,
            cfg.weight_scale,
            &mut rng,
            &device,
        );
        let critic = Critic::new(
            obs_dim,
            &p.hidden_layers_critic,
            p.hidden_activation,
            &mut rng,
            &device,
        );
        let integrator = DmpIntegrator::new(
            cfg.num_basis,
            cfg.segment_steps,
            cfg.substeps,
            cfg.alpha,
            cfg.alpha_phase,
        );
        let policy_opt = Adam::new(&policy, p.adam_epsilon);
        let critic_opt = Adam::new(&critic, p.adam_epsilon);
        Ok(Self {
            obs_norm: RunningMeanStd::new(obs_dim),
            reward_scaler: RewardScaler::new(p.num_envs),
            head: NdpHead::new(integrator, controller, dt),
            cfg,
            seed,
            obs_dim,
            act_dim,
            policy,
            critic,
            policy_opt,
            critic_opt,
            iteration: 0,
            env_steps: 0,
            episodes: 0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &NdpConfig {
        &self.cfg
    }

    /// Completed iterations.
    pub fn iteration(&self) -> u64 {
        self.iteration
    }

    /// Environment steps so far.
    pub fn env_steps(&self) -> u64 {
        self.env_steps
    }

    /// The policy.
    pub fn policy(&self) -> &NdpPolicy {
        &self.policy
    }

    /// The desired-state and mean-action head.
    pub fn head(&self) -> &NdpHead {
        &self.head
    }

    fn check_env(&self, env: &dyn VecEnv) -> Result<()> {
        check_step_env(env, self.obs_dim, self.act_dim, self.cfg.ppo.num_envs)?;
        if env.controller().is_none() {
            return Err(AlgoError::WrongTaskKind {
                algorithm: NAME,
                needed: "step-based environment with a tracking controller",
            });
        }
        Ok(())
    }

    fn normalized(&self, raw: &[f64]) -> Vec<f64> {
        let mut x = raw.to_vec();
        if self.cfg.ppo.normalize_observations {
            self.obs_norm
                .normalize(&mut x, self.cfg.ppo.clip_observations);
        }
        x
    }

    /// Starts segments for the copies whose `acting.step` is `None` and writes every
    /// copy's mean action; advances the step counters (a full segment ends itself).
    #[allow(clippy::too_many_arguments)]
    fn act_means(
        &self,
        policy: &NdpPolicy,
        acting: &mut Acting,
        obs: &[f64],
        pos: &[f64],
        vel: &[f64],
        means: &mut [f64],
        device: &Device,
        mut on_start: impl FnMut(usize),
    ) {
        let (od, dof, t) = (self.obs_dim, self.act_dim, self.cfg.segment_steps);
        let starting: Vec<usize> = (0..acting.step.len())
            .filter(|&k| acting.step[k].is_none())
            .collect();
        if !starting.is_empty() {
            let b = starting.len();
            let o = gather_rows(obs, od, &starting);
            let p0 = gather_rows(pos, dof, &starting);
            let v0 = gather_rows(vel, dof, &starting);
            let (y, z) = self
                .head
                .desired(policy, tensor2(&o, b, od, device), &p0, &v0);
            let (y, z) = (to_f64_vec(&y), to_f64_vec(&z));
            for (i, &k) in starting.iter().enumerate() {
                acting.des_pos[k] = y[i * dof * t..(i + 1) * dof * t].to_vec();
                acting.des_vel[k] = z[i * dof * t..(i + 1) * dof * t].to_vec();
                acting.step[k] = Some(0);
                on_start(k);
            }
        }
        for k in 0..acting.step.len() {
            let j = acting.step[k].expect("every copy is inside a segment");
            for d in 0..dof {
                let (p, dg) = self.head.controller.gains_of(d);
                let f = self.head.controller.feedback_of(d);
                let i = d * t + j;
                means[k * dof + d] = p * (acting.des_pos[k][i] - f * pos[k * dof + d])
                    + dg * (acting.des_vel[k][i] - f * vel[k * dof + d]);
            }
        }
    }

    /// Step 1: the rollout, segment by segment.
    fn rollout(
        &mut self,
        env: &mut dyn VecEnv,
        i: u64,
        device: &Device,
    ) -> Result<(Segments, Vec<f64>, EpisodeStats)> {
        let (n, od, dof) = (self.cfg.ppo.num_envs, self.obs_dim, self.act_dim);
        let t_seg = self.cfg.segment_steps;
        let gamma = self.cfg.ppo.discount;
        let steps = self.cfg.ppo.number_samples / n;
        let policy = inference_copy(&self.policy);
        let std = to_f64_vec(&policy.std());
        let mut noise_rngs: Vec<_> = (0..n as u64)
            .map(|k| stream_rng(self.seed, i, k, Stream::Exploration))
            .collect();

        let mut raw = vec![0.0; n * od];
        env.reset_all(derive_seed(self.seed, i, 0, Stream::EnvReset), &mut raw)?;
        self.reward_scaler.reset_returns();

        let mut seg = Segments::default();
        let mut stats = EpisodeStats::default();
        let mut open: Vec<usize> = vec![usize::MAX; n];
        let mut acting = Acting::new(n);
        let mut final_obs = vec![0.0; n * od];
        let mut outcomes = vec![StepOutcome::default(); n];
        let (mut ep_return, mut ep_len, mut ep_unstable) =
            (vec![0.0; n], vec![0usize; n], vec![false; n]);
        let (mut pos, mut vel) = (vec![0.0; n * dof], vec![0.0; n * dof]);
        let mut means = vec![0.0; n * dof];
        let mut actions = vec![0.0; n * dof];
        let mut eps = vec![0.0; dof];
        for _ in 0..steps {
            if self.cfg.ppo.normalize_observations {
                self.obs_norm.update(&raw, n);
            }
            let obs = self.normalized(&raw);
            env.controlled_state(&mut pos, &mut vel)?;
            self.act_means(
                &policy,
                &mut acting,
                &obs,
                &pos,
                &vel,
                &mut means,
                device,
                |k| {
                    open[k] = seg.count();
                    seg.obs.extend_from_slice(&obs[k * od..(k + 1) * od]);
                    seg.pos0.extend_from_slice(&pos[k * dof..(k + 1) * dof]);
                    seg.vel0.extend_from_slice(&vel[k * dof..(k + 1) * dof]);
                    let pad = vec![0.0; dof * t_seg];
                    seg.pos.extend_from_slice(&pad);
                    seg.vel.extend_from_slice(&pad);
                    seg.actions.extend_from_slice(&pad);
                    seg.len.push(0);
                    seg.reward.push(0.0);
                    seg.done.push(false);
                    seg.copy.push(k);
                },
            );
            for k in 0..n {
                fill_standard_normal(&mut noise_rngs[k], &mut eps);
                let s = open[k];
                let j = seg.len[s];
                for d in 0..dof {
                    let a = means[k * dof + d] + std[d] * eps[d];
                    actions[k * dof + d] = a;
                    let at = (s * dof + d) * t_seg + j;
                    seg.actions[at] = a;
                    seg.pos[at] = pos[k * dof + d];
                    seg.vel[at] = vel[k * dof + d];
                }
            }
            env.step_all(&actions, &mut raw, &mut final_obs, &mut outcomes)?;
            let mut rewards: Vec<f64> = outcomes.iter().map(|o| o.reward).collect();
            let dones: Vec<bool> = outcomes
                .iter()
                .map(|o| o.terminated || o.truncated)
                .collect();
            if self.cfg.ppo.normalize_rewards {
                self.reward_scaler
                    .scale(&mut rewards, &dones, gamma, self.cfg.ppo.clip_rewards);
            }
            for (k, o) in outcomes.iter().enumerate() {
                let s = open[k];
                let j = seg.len[s];
                seg.reward[s] += gamma.powi(j as i32) * rewards[k];
                seg.len[s] = j + 1;
                ep_return[k] += o.reward;
                ep_len[k] += 1;
                ep_unstable[k] |= o.unstable;
                if dones[k] {
                    stats.add(
                        ep_return[k],
                        ep_len[k],
                        o.success,
                        false,
                        ep_unstable[k],
                        &o.metrics,
                    );
                    ep_return[k] = 0.0;
                    ep_len[k] = 0;
                    ep_unstable[k] = false;
                    seg.done[s] = true;
                    if o.truncated && !o.terminated {
                        seg.truncations
                            .push((s, self.normalized(&final_obs[k * od..(k + 1) * od])));
                    }
                }
                acting.step[k] = if dones[k] || j + 1 == t_seg {
                    None
                } else {
                    Some(j + 1)
                };
            }
        }
        let last_obs = self.normalized(&raw);
        Ok((seg, last_obs, stats))
    }

    /// Log-probabilities `[B, T]` of the stored actions of segments `idx` under `policy`,
    /// and the means `[B·dof, T]`.
    fn score(
        &self,
        policy: &NdpPolicy,
        seg: &Segments,
        idx: &[usize],
        device: &Device,
    ) -> (Tensor<2>, Tensor<2>) {
        let (od, dof, t) = (self.obs_dim, self.act_dim, self.cfg.segment_steps);
        let b = idx.len();
        let rows = b * dof;
        let obs = tensor2(&gather_rows(&seg.obs, od, idx), b, od, device);
        let (y, z) = self.head.desired(
            policy,
            obs,
            &gather_rows(&seg.pos0, dof, idx),
            &gather_rows(&seg.vel0, dof, idx),
        );
        let mean = self.head.mean_actions(
            y,
            z,
            &gather_rows(&seg.pos, dof * t, idx),
            &gather_rows(&seg.vel, dof * t, idx),
        );
        let act = tensor2(&gather_rows(&seg.actions, dof * t, idx), rows, t, device);
        let std = policy.std(); // [1, dof]
        // σ per row (row r is DoF r mod dof), then the sum of the squares over the DoFs.
        let std_rows = std.clone().repeat_dim(0, b).reshape([rows, 1]);
        let zsq = ((act - mean.clone()) / std_rows).square();
        let logp = zsq
            .reshape([b, dof, t])
            .sum_dim(1)
            .reshape([b, t])
            .mul_scalar(-0.5)
            .sub(std.log().sum().reshape([1, 1]))
            .sub_scalar(0.5 * dof as f64 * LN_2PI);
        (logp, mean)
    }

    /// Runs one iteration on `env` and returns its metrics.
    pub fn run_iteration(&mut self, env: &mut dyn VecEnv) -> Result<IterationRecord> {
        self.check_env(env)?;
        let i = self.iteration + 1;
        let t_start = Instant::now();
        let device = train_device();
        let inner = device.clone().inner();
        let (n, od, dof) = (self.cfg.ppo.num_envs, self.obs_dim, self.act_dim);
        let t_seg = self.cfg.segment_steps;
        let batch = (self.cfg.ppo.number_samples / n) * n;

        // 1. Rollout.
        let (mut seg, last_obs, stats) = self.rollout(env, i, &inner)?;
        for (idx, &ret) in stats.returns.iter().enumerate() {
            check_value(ret, &format!("return of episode {idx}"), i)?;
        }
        let time_sampling = secs(t_start);

        // 2. Values at the segment starts, old log-probabilities and means.
        let t_update = Instant::now();
        let num_seg = seg.count();
        let all: Vec<usize> = (0..num_seg).collect();
        let old_policy = inference_copy(&self.policy);
        let critic0 = inference_copy(&self.critic);
        let (old_logp, old_mean) = self.score(&old_policy, &seg, &all, &inner);
        let old_logp = to_f64_vec(&old_logp);
        let old_mean = to_f64_vec(&old_mean);
        let old_std = to_f64_vec(&old_policy.std());
        let values = to_f64_vec(&critic0.values(tensor2(&seg.obs, num_seg, od, &inner)));
        let last_values = to_f64_vec(&critic0.values(tensor2(&last_obs, n, od, &inner)));
        let gamma = self.cfg.ppo.discount;
        if !seg.truncations.is_empty() {
            let fin: Vec<f64> = seg
                .truncations
                .iter()
                .flat_map(|(_, o)| o.iter().copied())
                .collect();
            let v_fin =
                to_f64_vec(&critic0.values(tensor2(&fin, seg.truncations.len(), od, &inner)));
            for ((s, _), v) in seg.truncations.iter().zip(v_fin) {
                seg.reward[*s] += gamma.powi(seg.len[*s] as i32) * v;
            }
        }

        // 3. Segment-level GAE, value targets, per-step advantages.
        let seg_adv = segment_gae(
            &seg.reward,
            &seg.len,
            &seg.done,
            &seg.copy,
            &values,
            &last_values,
            gamma,
            self.cfg.ppo.gae_lambda,
        );
        let returns: Vec<f64> = seg_adv.iter().zip(&values).map(|(a, v)| a + v).collect();
        let mut step_adv: Vec<f64> = seg
            .len
            .iter()
            .zip(&seg_adv)
            .flat_map(|(&l, &a)| std::iter::repeat_n(a, l))
            .collect();
        if self.cfg.ppo.normalize_advantages {
            normalize_advantages(&mut step_adv);
        }
        let mut adv = vec![0.0; num_seg * t_seg];
        let mut it = step_adv.into_iter();
        for (s, &l) in seg.len.iter().enumerate() {
            for j in 0..l {
                adv[s * t_seg + j] = it.next().expect("one advantage per step");
            }
        }
        let mask = seg.mask(t_seg);

        // 4. Policy update over shuffled segment minibatches.
        let frac = self.cfg.ppo.lr_frac(i);
        let lr = self.cfg.ppo.learning_rate * frac;
        let chunk = num_seg.div_ceil(self.cfg.ppo.number_minibatches).max(1);
        let eps = self.cfg.ppo.ratio_clip;
        let (mut loss_sum, mut clip_sum, mut steps_done) = (0.0, 0.0, 0usize);
        for epoch in 0..self.cfg.ppo.epochs {
            let perm = permutation(
                &mut stream_rng(self.seed, i, epoch as u64, Stream::Minibatch),
                num_seg,
            );
            for idx in perm.chunks(chunk) {
                let count: f64 = gather_rows(&mask, t_seg, idx).iter().sum();
                // The minibatch's mean over its valid steps as the sum of its shards'
                // masked sums over `count`; the entropy term weighted by the shard's
                // share of valid steps.
                let sharded =
                    sharded_gradients(&self.policy, idx.len(), SHARDS, |policy, range| {
                        let rows = &idx[range];
                        let b = rows.len();
                        let m_host = gather_rows(&mask, t_seg, rows);
                        let shard_count: f64 = m_host.iter().sum();
                        let m = tensor2(&m_host, b, t_seg, &device);
                        let logp_old =
                            tensor2(&gather_rows(&old_logp, t_seg, rows), b, t_seg, &device);
                        let a = tensor2(&gather_rows(&adv, t_seg, rows), b, t_seg, &device);
                        let (logp, _) = self.score(policy, &seg, rows, &device);
                        let ratio = (logp - logp_old).exp();
                        let surr1 = ratio.clone() * a.clone();
                        let surr2 = ratio.clone().clamp(1.0 - eps, 1.0 + eps) * a;
                        let mut loss = (surr1.min_pair(surr2) * m).sum().div_scalar(count).neg();
                        if self.cfg.ppo.entropy_loss_penalty > 0.0 {
                            let entropy = policy
                                .std()
                                .log()
                                .sum()
                                .add_scalar(0.5 * dof as f64 * (1.0 + LN_2PI));
                            loss = loss
                                - entropy.mul_scalar(
                                    self.cfg.ppo.entropy_loss_penalty * shard_count / count,
                                );
                        }
                        let clipped = to_f64_vec(&ratio)
                            .iter()
                            .zip(&m_host)
                            .filter(|(x, m)| **m > 0.0 && (*x - 1.0).abs() > eps)
                            .count();
                        (loss, clipped)
                    });
                loss_sum += check_value(sharded.loss, names::LOSS_POLICY, i)?;
                self.policy_opt
                    .step_with(&mut self.policy, sharded.grads, lr);
                clip_sum += sharded.aux.iter().sum::<usize>() as f64 / count;
                steps_done += 1;
            }
        }
        check_params(&self.policy, i)?;
        let time_policy = secs(t_update);

        // 5. Critic on the segment starts.
        let t_critic = Instant::now();
        let (critic_sum, critic_steps) = fit_critic(
            &mut self.critic,
            &mut self.critic_opt,
            &self.cfg.ppo,
            self.seed,
            i,
            &seg.obs,
            od,
            &returns,
            &values,
            chunk,
            self.cfg.ppo.lr_critic * frac,
        )?;
        check_params(&self.critic, i)?;
        let time_critic = secs(t_critic);

        // Statistics of the new policy against the sampling policy, per valid step.
        let new_policy = inference_copy(&self.policy);
        let (_, new_mean) = self.score(&new_policy, &seg, &all, &inner);
        let new_mean = to_f64_vec(&new_mean);
        let new_std = to_f64_vec(&new_policy.std());
        let mut kl_means = Vec::with_capacity(batch);
        for (s, &l) in seg.len.iter().enumerate() {
            for j in 0..l {
                let kl: f64 = (0..dof)
                    .map(|d| {
                        let at = (s * dof + d) * t_seg + j;
                        0.5 * ((new_mean[at] - old_mean[at]) / old_std[d]).powi(2)
                    })
                    .sum();
                kl_means.push(kl);
            }
        }
        let entropy =
            |s: &[f64]| s.iter().map(|x| x.ln()).sum::<f64>() + 0.5 * dof as f64 * (1.0 + LN_2PI);
        let kl_cov: f64 = old_std
            .iter()
            .zip(&new_std)
            .map(|(o, s)| 0.5 * ((s / o).powi(2) - 1.0) + (o / s).ln())
            .sum();

        self.iteration = i;
        self.env_steps += batch as u64;
        self.episodes += stats.count() as u64;

        let mut rec = IterationRecord::new(NAME, i);
        rec.push(names::ENV_STEPS, self.env_steps as f64);
        rec.push(names::EPISODES, self.episodes as f64);
        stats.write_charts(&mut rec, false);
        rec.push(names::LEARNING_RATE, lr);
        rec.push(names::LOSS_POLICY, loss_sum / steps_done as f64);
        rec.push(names::LOSS_CRITIC, critic_sum / critic_steps as f64);
        rec.push(names::CLIP_FRACTION, clip_sum / steps_done as f64);
        rec.push(
            names::EXPLAINED_VARIANCE,
            explained_variance(&values, &returns),
        );
        rec.push(names::ENTROPY, entropy(&new_std));
        rec.push(
            names::MEAN_STD,
            new_std.iter().sum::<f64>() / new_std.len() as f64,
        );
        rec.push(names::KL_MEAN, crate::common::mean(&kl_means));
        rec.push(
            names::KL_MEAN_MAX,
            kl_means.iter().copied().fold(0.0, f64::max),
        );
        rec.push(names::KL_COV, kl_cov);
        rec.push(names::TIME_SAMPLING, time_sampling);
        rec.push(names::TIME_UPDATE, time_policy);
        rec.push(names::TIME_CRITIC, time_critic);
        rec.push(names::TIME_TOTAL, secs(t_start));
        stats.metrics.write(&mut rec);
        Ok(rec)
    }

    /// Evaluates the mean policy (no action noise) with the frozen observation
    /// normaliser, in the rounds of [`crate::ppo::Ppo::eval_mean_policy`].
    pub fn eval_mean_policy(
        &self,
        env: &mut dyn VecEnv,
        episodes: usize,
        seed: u64,
    ) -> Result<EvalResult> {
        self.check_env(env)?;
        let (n, dof) = (self.cfg.ppo.num_envs, self.act_dim);
        let t_seg = self.cfg.segment_steps;
        let device = train_device().inner();
        let policy = inference_copy(&self.policy);
        let acting = std::cell::RefCell::new(Acting::new(n));
        let (mut pos, mut vel) = (vec![0.0; n * dof], vec![0.0; n * dof]);
        eval_rounds(
            env,
            episodes,
            seed,
            &mut |_| {
                *acting.borrow_mut() = Acting::new(n);
                Ok(())
            },
            &mut |env, raw, actions| {
                let obs = self.normalized(raw);
                env.controlled_state(&mut pos, &mut vel)?;
                let mut acting = acting.borrow_mut();
                self.act_means(
                    &policy,
                    &mut acting,
                    &obs,
                    &pos,
                    &vel,
                    actions,
                    &device,
                    |_| {},
                );
                // Only each copy's first episode counts, so segments simply run on.
                for s in acting.step.iter_mut() {
                    let j = s.expect("inside a segment");
                    *s = if j + 1 == t_seg { None } else { Some(j + 1) };
                }
                Ok(())
            },
        )
    }

    crate::ppo::step_learner_state!();
}

/// GAE over segments (see the module docs): segment s of copy `copy[s]` has `len[s]`
/// steps, discounted reward `reward[s]`, start value `values[s]` and ends its episode if
/// `done[s]`; each copy's last segment bootstraps from `last_values[copy]`. Segments
/// must be listed in the order they started.
#[allow(clippy::too_many_arguments)]
pub fn segment_gae(
    reward: &[f64],
    len: &[usize],
    done: &[bool],
    copy: &[usize],
    values: &[f64],
    last_values: &[f64],
    gamma: f64,
    lambda: f64,
) -> Vec<f64> {
    let mut adv = vec![0.0; reward.len()];
    let mut next_value = last_values.to_vec();
    let mut next_adv = vec![0.0; last_values.len()];
    for s in (0..reward.len()).rev() {
        let k = copy[s];
        let not_done = if done[s] { 0.0 } else { 1.0 };
        let disc = gamma.powi(len[s] as i32);
        let delta = reward[s] + disc * next_value[k] * not_done - values[s];
        let a = delta + disc * lambda * not_done * next_adv[k];
        adv[s] = a;
        next_adv[k] = a;
        next_value[k] = values[s];
    }
    adv
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PpoConfig;
    use crate::testing::PointMass;

    /// Scoring is consistent with sampling: re-running the network and the integration
    /// from each segment's start and taking the mean at each step's own index gives back
    /// the mean the action was sampled around, i.e. `action − mean = σ ε` with the noise
    /// of the copy's exploration stream, for every stored step.
    #[test]
    fn scored_means_are_the_sampling_means() {
        /// f32 network arithmetic against the host-side PD on f32 desired states.
        const TOL: f64 = 1e-4;
        let cfg = NdpConfig {
            ppo: PpoConfig {
                number_samples: 4 * 23,
                num_envs: 4,
                number_minibatches: 2,
                hidden_layers_policy: vec![8],
                hidden_layers_critic: vec![8],
                initial_std: 0.3,
                ..PpoConfig::default()
            },
            weight_scale: 3.0,
            ..NdpConfig::default()
        };
        let mut env = PointMass::new(4);
        let controller = env.controller().unwrap();
        let mut ndp = Ndp::new(cfg, 4, 2, controller, env.spec().dt, 3).unwrap();
        // Move the network off its near-zero initial output so the DMP does something.
        ndp.policy.net.visit_prefixed_mut("p", &mut |_, t| {
            *t = leaf(t.clone().inner().mul_scalar(30.0));
        });
        let device = train_device().inner();
        let (seg, _, _) = ndp.rollout(&mut env, 1, &device).unwrap();
        // 23 steps per copy with 20-step episodes: segments of 5, 5, 5, 5, then 3.
        assert_eq!(seg.count(), 4 * 5);
        assert!(seg.len.iter().all(|&l| l == 5 || l == 3));
        let all: Vec<usize> = (0..seg.count()).collect();
        let policy = inference_copy(&ndp.policy);
        let (logp, mean) = ndp.score(&policy, &seg, &all, &device);
        let (logp, mean) = (to_f64_vec(&logp), to_f64_vec(&mean));
        let std = to_f64_vec(&policy.std());
        let t = ndp.cfg.segment_steps;
        // The log-density of each step against its closed form.
        let mut worst_logp = 0.0f64;
        for s in 0..seg.count() {
            for j in 0..seg.len[s] {
                let expect: f64 = (0..2)
                    .map(|d| {
                        let at = (s * 2 + d) * t + j;
                        let z = (seg.actions[at] - mean[at]) / std[d];
                        -0.5 * z * z - std[d].ln() - 0.5 * LN_2PI
                    })
                    .sum();
                worst_logp = worst_logp.max((logp[s * t + j] - expect).abs());
            }
        }
        assert!(worst_logp < TOL, "largest log-density error {worst_logp:e}");
        let mut worst = 0.0f64;
        let mut spread = 0.0f64;
        for k in 0..4 {
            let mut rng = stream_rng(ndp.seed, 1, k as u64, Stream::Exploration);
            let mut eps = vec![0.0; 2];
            for s in (0..seg.count()).filter(|&s| seg.copy[s] == k) {
                for j in 0..seg.len[s] {
                    fill_standard_normal(&mut rng, &mut eps);
                    for d in 0..2 {
                        let at = (s * 2 + d) * t + j;
                        let noise = seg.actions[at] - mean[at];
                        worst = worst.max((noise - std[d] * eps[d]).abs());
                        spread = spread.max(mean[at].abs());
                    }
                }
            }
        }
        assert!(worst < TOL, "largest difference {worst:e}");
        assert!(
            spread > 0.1,
            "the means should not all be near zero: {spread}"
        );
    }

    /// With segments of one step, segment GAE is PPO's per-step GAE.
    #[test]
    fn one_step_segments_give_ppo_gae() {
        const TOL: f64 = 1e-12;
        let (steps, n, gamma, lambda) = (7usize, 3usize, 0.9, 0.8);
        let f = |i: usize| ((i * 7919) % 13) as f64 / 13.0 - 0.4;
        let rewards: Vec<f64> = (0..steps * n).map(f).collect();
        let values: Vec<f64> = (0..steps * n).map(|i| f(i + 5) * 2.0).collect();
        let dones: Vec<bool> = (0..steps * n).map(|i| i % 5 == 3).collect();
        let last: Vec<f64> = (0..n).map(|k| f(k + 11)).collect();
        let expect = crate::ppo::gae(&rewards, &values, &dones, &last, gamma, lambda);
        let copy: Vec<usize> = (0..steps * n).map(|i| i % n).collect();
        let got = segment_gae(
            &rewards,
            &vec![1; steps * n],
            &dones,
            &copy,
            &values,
            &last,
            gamma,
            lambda,
        );
        let worst = got
            .iter()
            .zip(&expect)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < TOL, "largest difference {worst:e}");
    }
}
