//! The built, immutable movement primitive and its stateless evaluation.
//!
//! # Parameter layout
//! One parameter vector per trajectory: the learned τ (if `learn_tau`), the learned delay
//! (if `learn_delay`), then the weights DoF-major — for each DoF its `num_basis` weights,
//! followed by its goal for DMP and ProDMP (unless the ProDMP's `disable_goal`).
//!
//! # Shapes
//! `times` has T entries (absolute seconds); positions and velocities are time-major,
//! `[T, num_dof]` for one trajectory and `[batch, T, num_dof]` for a batch, flattened.
//!
//! # Speed
//! Evaluation allocates nothing: per-call scratch lives on the stack (which bounds the
//! number of basis functions by [`MAX_BASIS`]). When τ and the delay are not learned, the
//! basis rows of the default grid (dt, 2dt, …, duration) are computed once at build time,
//! and a call with exactly those times only does the small per-trajectory products.

use crate::MpError;
use crate::basis::NormalizedRbf;
use crate::config::{Common, MpConfig};
use crate::dmp::{Dmp, DmpCache};
use crate::kernel::{self, DmpState, Kernel, LANES, Lanes};
use crate::prodmp::{self, ProDmp, Tables};
use crate::promp::ProMp;

/// Largest total number of basis functions (learned plus padding) per DoF.
pub const MAX_BASIS: usize = 64;
/// Largest number of per-DoF columns of a linear generator (ProDMP: weights, goal, y₀, τẏ₀).
pub(crate) const MAX_COLS: usize = MAX_BASIS + 3;
/// Time steps whose basis rows are computed together when they are not cached.
const CHUNK: usize = 16;

/// Rows of a generator that is linear in per-DoF coefficients (ProMP, ProDMP).
pub(crate) trait LinearRows {
    /// Per-evaluation data that does not depend on the output time.
    type Ctx;
    /// Columns per row.
    fn ncols(&self) -> usize;
    /// Prepares an evaluation with (clipped) τ and delay starting at `init_time`.
    fn context(&self, tau: f64, delay: f64, init_time: f64) -> Self::Ctx;
    /// Position and velocity rows at absolute time `t`, `ncols` each.
    fn rows(&self, ctx: &Self::Ctx, t: f64, pos: &mut [f64], vel: &mut [f64]);
    /// Coefficients of one DoF from its weights and initial state.
    fn coeffs(&self, ctx: &Self::Ctx, weights: &[f64], y0: f64, v0: f64, out: &mut [f64]);
    /// Constant added to the position of one DoF.
    fn pos_offset(&self, y0: f64) -> f64;
    /// The rows of the default grid, when τ and delay are fixed.
    fn cache(&self) -> Option<&RowCache>;
    /// Whether the cache (built for a start at time 0) applies to `init_time`.
    fn cache_valid(&self, init_time: f64, delay: f64) -> bool;
    /// Column and scale of weight parameter `k` of a DoF (for the trajectory distribution).
    fn weight_columns(&self, k: usize) -> (usize, f64);
}

/// Position and velocity rows on the default grid, `[T, ncols]` each.
#[derive(Clone, Debug)]
pub(crate) struct RowCache {
    pub pos: Vec<f64>,
    pub vel: Vec<f64>,
}

fn build_row_cache<E: LinearRows>(e: &E, grid: &[f64], tau: f64, delay: f64) -> RowCache {
    let nc = e.ncols();
    let ctx = e.context(tau, delay, 0.0);
    let mut pos = vec![0.0; grid.len() * nc];
    let mut vel = vec![0.0; grid.len() * nc];
    for (i, &t) in grid.iter().enumerate() {
        e.rows(
            &ctx,
            t,
            &mut pos[i * nc..(i + 1) * nc],
            &mut vel[i * nc..(i + 1) * nc],
        );
    }
    RowCache { pos, vel }
}

#[derive(Clone, Debug)]
pub(crate) enum Engine {
    ProMp(ProMp),
    Dmp(Dmp),
    ProDmp(ProDmp),
}

/// A built movement primitive: immutable, `Send + Sync`, evaluated without allocation.
///
/// Build one with [`MpConfig::build`]. See the [module docs](crate::primitive) for the
/// parameter layout and shapes.
#[derive(Clone, Debug)]
pub struct MovementPrimitive {
    config: MpConfig,
    num_dof: usize,
    learn_tau: bool,
    learn_delay: bool,
    num_phase_params: usize,
    weights_per_dof: usize,
    tau: f64,
    delay: f64,
    tau_bounds: (f64, f64),
    delay_bounds: (f64, f64),
    duration: f64,
    dt: f64,
    grid: Vec<f64>,
    pub(crate) engine: Engine,
}

pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, MpError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(MpError::NonPositive { name, value })
    }
}

fn non_negative(name: &'static str, value: f64) -> Result<f64, MpError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(MpError::Negative { name, value })
    }
}

pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, MpError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(MpError::NonFinite { name, value })
    }
}

pub(crate) fn check_finite(name: &'static str, values: &[f64]) -> Result<(), MpError> {
    if values.iter().all(|v| v.is_finite()) {
        return Ok(());
    }
    let (index, &value) = values
        .iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
        .expect("a non-finite value exists");
    Err(MpError::NonFiniteInput { name, index, value })
}

pub(crate) fn check_len(
    name: &'static str,
    values: &[f64],
    expected: usize,
) -> Result<(), MpError> {
    if values.len() == expected {
        Ok(())
    } else {
        Err(MpError::LengthMismatch {
            name,
            expected,
            actual: values.len(),
        })
    }
}

fn check_bounds(
    name: &'static str,
    (lower, upper): (f64, f64),
    min_lower: f64,
    strict: bool,
) -> Result<(), MpError> {
    let lower_ok = if strict {
        lower > min_lower
    } else {
        lower >= min_lower
    };
    if lower.is_finite() && upper.is_finite() && lower_ok && lower <= upper {
        Ok(())
    } else {
        Err(MpError::InvalidBounds { name, lower, upper })
    }
}

impl MovementPrimitive {
    pub(crate) fn new(config: MpConfig) -> Result<Self, MpError> {
        let c: Common = config.common();
        if c.num_dof == 0 {
            return Err(MpError::ZeroCount { name: "num_dof" });
        }
        if c.num_basis == 0 {
            return Err(MpError::ZeroCount { name: "num_basis" });
        }
        let total = c.num_basis + c.num_basis_zero_start + c.num_basis_zero_goal;
        if total > MAX_BASIS {
            return Err(MpError::TooManyBasisFunctions {
                total,
                max: MAX_BASIS,
            });
        }
        positive("basis_bandwidth_factor", c.basis_bandwidth_factor)?;
        finite("weights_scale", c.weights_scale)?;
        let duration = positive("duration", c.duration)?;
        let dt = positive("dt", c.dt)?;
        let steps = (duration / dt).round();
        if steps < 1.0 {
            return Err(MpError::NoTimeSteps { dt, duration });
        }
        let steps = steps as usize;
        let grid: Vec<f64> = (1..=steps)
            .map(|i| duration * i as f64 / steps as f64)
            .collect();
        let tau = positive("tau", c.tau.unwrap_or(duration))?;
        let delay = non_negative("delay", c.delay)?;
        let tau_bounds = c.tau_bounds.unwrap_or((2.0 * dt, duration));
        let delay_bounds = c.delay_bounds.unwrap_or((0.0, duration - 2.0 * dt));
        if c.learn_tau {
            check_bounds("tau_bounds", tau_bounds, 0.0, true)?;
        }
        if c.learn_delay {
            check_bounds("delay_bounds", delay_bounds, 0.0, false)?;
        }
        let fixed = !c.learn_tau && !c.learn_delay;
        let first = c.num_basis_zero_start;
        let learned = c.num_basis;

        let (engine, weights_per_dof) = match &config {
            MpConfig::Promp(_) => {
                let mut e = ProMp {
                    basis: NormalizedRbf::linear(total, c.basis_bandwidth_factor),
                    first,
                    learned,
                    weights_scale: c.weights_scale,
                    add_init_pos: c.num_basis_zero_start > 0,
                    cache: None,
                };
                if fixed {
                    e.cache = Some(build_row_cache(&e, &grid, tau, delay));
                }
                (Engine::ProMp(e), learned)
            }
            MpConfig::Dmp(d) => {
                finite("goal_scale", d.goal_scale)?;
                positive("alpha", d.alpha)?;
                positive("alpha_phase", d.alpha_phase)?;
                let mut e = Dmp {
                    basis: NormalizedRbf::exponential(
                        total,
                        c.basis_bandwidth_factor,
                        d.alpha_phase,
                    ),
                    first,
                    learned,
                    alpha: d.alpha,
                    alpha_phase: d.alpha_phase,
                    weights_scale: c.weights_scale,
                    goal_scale: d.goal_scale,
                    cache: None,
                };
                if fixed {
                    let cache: DmpCache = e.build_cache(&grid, tau, delay);
                    e.cache = Some(cache);
                }
                (Engine::Dmp(e), learned + 1)
            }
            MpConfig::Prodmp(p) => {
                finite("goal_scale", p.goal_scale)?;
                let alpha = positive("alpha", p.alpha)?;
                if alpha > prodmp::ALPHA_MAX {
                    return Err(MpError::AlphaTooLarge {
                        alpha,
                        max: prodmp::ALPHA_MAX,
                    });
                }
                positive("alpha_phase", p.alpha_phase)?;
                let basis_dt = positive("basis_dt", p.basis_dt)?;
                let delta = basis_dt / tau;
                let points = Tables::points_for(delta);
                let max_points = prodmp::MAX_TABLE_ENTRIES / (learned + 1);
                if points > max_points {
                    return Err(MpError::GridTooLarge {
                        points,
                        max: max_points,
                    });
                }
                let basis =
                    NormalizedRbf::exponential(total, c.basis_bandwidth_factor, p.alpha_phase);
                let tables = Tables::new(&basis, first, learned, alpha, p.alpha_phase, delta);
                let auto = if p.auto_scale_basis {
                    tables.auto_scale()
                } else {
                    vec![1.0; learned + 1]
                };
                let mut col_scale: Vec<f64> = auto[..learned]
                    .iter()
                    .map(|a| a * c.weights_scale)
                    .collect();
                col_scale.push(auto[learned] * p.goal_scale);
                let mut e = ProDmp {
                    tables,
                    learned,
                    alpha,
                    col_scale,
                    relative_goal: p.relative_goal,
                    disable_goal: p.disable_goal,
                    cache: None,
                };
                if fixed {
                    e.cache = Some(build_row_cache(&e, &grid, tau, delay));
                }
                (Engine::ProDmp(e), learned + usize::from(!p.disable_goal))
            }
        };

        Ok(Self {
            num_dof: c.num_dof,
            learn_tau: c.learn_tau,
            learn_delay: c.learn_delay,
            num_phase_params: usize::from(c.learn_tau) + usize::from(c.learn_delay),
            weights_per_dof,
            tau,
            delay,
            tau_bounds,
            delay_bounds,
            duration,
            dt,
            grid,
            engine,
            config,
        })
    }

    /// The configuration this primitive was built from.
    pub fn config(&self) -> &MpConfig {
        &self.config
    }

    /// Length of a parameter vector: learned τ, learned delay, then the weights DoF-major
    /// (plus the goal per DoF for DMP/ProDMP). Box pushing (ProMP, 7 DoF × 5) has 35.
    pub fn num_params(&self) -> usize {
        self.num_phase_params + self.num_dof * self.weights_per_dof
    }

    /// Number of degrees of freedom.
    pub fn num_dof(&self) -> usize {
        self.num_dof
    }

    /// Number of learned phase parameters at the front of the parameter vector (0, 1 or 2).
    pub fn num_phase_params(&self) -> usize {
        self.num_phase_params
    }

    /// Parameters per DoF after the phase parameters (weights, plus the goal for DMP/ProDMP).
    pub fn weights_per_dof(&self) -> usize {
        self.weights_per_dof
    }

    /// Whether τ is the first parameter.
    pub fn learns_tau(&self) -> bool {
        self.learn_tau
    }

    /// Whether the delay is a parameter (after τ when both are learned).
    pub fn learns_delay(&self) -> bool {
        self.learn_delay
    }

    /// Bounds of the learned τ in seconds (the task's, or [2dt, duration]).
    pub fn tau_bounds(&self) -> (f64, f64) {
        self.tau_bounds
    }

    /// Bounds of the learned delay in seconds (the task's, or [0, duration − 2dt]).
    pub fn delay_bounds(&self) -> (f64, f64) {
        self.delay_bounds
    }

    /// Episode duration in seconds.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Control time step in seconds.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Number of points T of the default time grid.
    pub fn num_times(&self) -> usize {
        self.grid.len()
    }

    /// The default time grid dt, 2dt, …, duration (exactly `duration · i / T`), for a start at
    /// time 0. Evaluating exactly on it uses the pre-computed basis when τ/delay are fixed.
    pub fn default_times(&self) -> &[f64] {
        &self.grid
    }

    /// Writes the default grid shifted by `init_time` into `out` (length [`Self::num_times`]).
    pub fn times_into(&self, init_time: f64, out: &mut [f64]) -> Result<(), MpError> {
        check_len("out", out, self.grid.len())?;
        for (o, &g) in out.iter_mut().zip(&self.grid) {
            *o = init_time + g;
        }
        Ok(())
    }

    /// Lower and upper parameter bounds: τ and delay bounds for the learned phase
    /// parameters, ±∞ for the weights and goals.
    pub fn param_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.num_params();
        let mut lower = vec![f64::NEG_INFINITY; n];
        let mut upper = vec![f64::INFINITY; n];
        let mut i = 0;
        if self.learn_tau {
            (lower[i], upper[i]) = self.tau_bounds;
            i += 1;
        }
        if self.learn_delay {
            (lower[i], upper[i]) = self.delay_bounds;
        }
        (lower, upper)
    }

    /// Copies `params` into `out` with τ and delay clipped to their bounds.
    pub fn clip_params(&self, params: &[f64], out: &mut [f64]) -> Result<(), MpError> {
        check_len("params", params, self.num_params())?;
        check_len("out", out, self.num_params())?;
        out.copy_from_slice(params);
        let mut i = 0;
        if self.learn_tau {
            out[i] = out[i].clamp(self.tau_bounds.0, self.tau_bounds.1);
            i += 1;
        }
        if self.learn_delay {
            out[i] = out[i].clamp(self.delay_bounds.0, self.delay_bounds.1);
        }
        Ok(())
    }

    /// The raw (unclipped) learned τ of `params`, or the fixed τ. NaN if `params` is too
    /// short to hold it, so that a validity check on the result fails.
    pub fn tau(&self, params: &[f64]) -> f64 {
        if self.learn_tau {
            params.first().copied().unwrap_or(f64::NAN)
        } else {
            self.tau
        }
    }

    /// The raw (unclipped) learned delay of `params`, or the fixed delay. NaN if `params`
    /// is too short to hold it.
    pub fn delay(&self, params: &[f64]) -> f64 {
        if self.learn_delay {
            params
                .get(usize::from(self.learn_tau))
                .copied()
                .unwrap_or(f64::NAN)
        } else {
            self.delay
        }
    }

    /// τ and delay the trajectory of `params` actually uses (clipped to the bounds).
    pub(crate) fn phase_of(&self, params: &[f64]) -> (f64, f64) {
        let tau = if self.learn_tau {
            params[0].clamp(self.tau_bounds.0, self.tau_bounds.1)
        } else {
            self.tau
        };
        let delay = if self.learn_delay {
            params[usize::from(self.learn_tau)].clamp(self.delay_bounds.0, self.delay_bounds.1)
        } else {
            self.delay
        };
        (tau, delay)
    }

    fn phase_fixed(&self) -> bool {
        !self.learn_tau && !self.learn_delay
    }

    /// One trajectory.
    ///
    /// `params`: raw parameters, length [`Self::num_params`] (τ and delay are clipped
    /// internally); `init_pos`, `init_vel`: the state at `init_time`, length `num_dof`;
    /// `times`: T absolute times in seconds; `pos_out`, `vel_out`: `[T, num_dof]`
    /// time-major. Allocates nothing.
    #[allow(clippy::too_many_arguments)]
    pub fn trajectory_into(
        &self,
        params: &[f64],
        init_time: f64,
        init_pos: &[f64],
        init_vel: &[f64],
        times: &[f64],
        pos_out: &mut [f64],
        vel_out: &mut [f64],
    ) -> Result<(), MpError> {
        check_len("params", params, self.num_params())?;
        self.trajectories_into(
            params, init_time, init_pos, init_vel, times, pos_out, vel_out,
        )
    }

    /// A batch of trajectories sharing `init_time` and `times`.
    ///
    /// `params`: `[batch, num_params]`; `init_pos`, `init_vel`: `[batch, num_dof]`;
    /// `times`: `[T]`; `pos_out`, `vel_out`: `[batch, T, num_dof]`. The batch size is
    /// `params.len() / num_params`. Allocates nothing; validates all inputs first, so on
    /// error the outputs are untouched.
    #[allow(clippy::too_many_arguments)]
    pub fn trajectories_into(
        &self,
        params: &[f64],
        init_time: f64,
        init_pos: &[f64],
        init_vel: &[f64],
        times: &[f64],
        pos_out: &mut [f64],
        vel_out: &mut [f64],
    ) -> Result<(), MpError> {
        let batch = self.check_batch(
            params, init_time, init_pos, init_vel, times, pos_out, vel_out,
        )?;
        let args = BatchArgs {
            params,
            init_time,
            init_pos,
            init_vel,
            times,
            pos_out,
            vel_out,
            batch,
        };
        match &self.engine {
            Engine::ProMp(e) => kernel::dispatch(LinearBatch {
                mp: self,
                e,
                a: args,
            }),
            Engine::ProDmp(e) => kernel::dispatch(LinearBatch {
                mp: self,
                e,
                a: args,
            }),
            Engine::Dmp(e) => kernel::dispatch(DmpBatch {
                mp: self,
                e,
                a: args,
            }),
        }
        Ok(())
    }

    /// One trajectory on the default grid shifted by `init_time` (allocating convenience).
    pub fn trajectory(
        &self,
        params: &[f64],
        init_time: f64,
        init_pos: &[f64],
        init_vel: &[f64],
    ) -> Result<Trajectory, MpError> {
        let nt = self.grid.len();
        let mut times = vec![0.0; nt];
        self.times_into(init_time, &mut times)?;
        let mut pos = vec![0.0; nt * self.num_dof];
        let mut vel = vec![0.0; nt * self.num_dof];
        self.trajectory_into(
            params, init_time, init_pos, init_vel, &times, &mut pos, &mut vel,
        )?;
        Ok(Trajectory {
            num_dof: self.num_dof,
            times,
            pos,
            vel,
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn check_batch(
        &self,
        params: &[f64],
        init_time: f64,
        init_pos: &[f64],
        init_vel: &[f64],
        times: &[f64],
        pos_out: &[f64],
        vel_out: &[f64],
    ) -> Result<usize, MpError> {
        let np = self.num_params();
        if !params.len().is_multiple_of(np) {
            return Err(MpError::NotWholeRows {
                name: "params",
                row: np,
                actual: params.len(),
            });
        }
        let batch = params.len() / np;
        let d = self.num_dof;
        check_len("init_pos", init_pos, batch * d)?;
        check_len("init_vel", init_vel, batch * d)?;
        check_len("pos_out", pos_out, batch * times.len() * d)?;
        check_len("vel_out", vel_out, batch * times.len() * d)?;
        check_finite("params", params)?;
        check_finite("init_pos", init_pos)?;
        check_finite("init_vel", init_vel)?;
        check_finite("times", times)?;
        if !init_time.is_finite() {
            return Err(MpError::NonFiniteInput {
                name: "init_time",
                index: 0,
                value: init_time,
            });
        }
        if let Engine::Dmp(_) = self.engine {
            let mut prev = init_time;
            for (index, &time) in times.iter().enumerate() {
                if time < prev {
                    return Err(MpError::TimesNotIncreasing {
                        index,
                        time,
                        init_time,
                    });
                }
                prev = time;
            }
        }
        if !matches!(self.engine, Engine::ProMp(_)) {
            for b in 0..batch {
                let (_, delay) = self.phase_of(&params[b * np..(b + 1) * np]);
                if init_time < delay && init_vel[b * d..(b + 1) * d].iter().any(|&v| v != 0.0) {
                    return Err(MpError::VelocityBeforeDelay { init_time, delay });
                }
            }
        }
        Ok(batch)
    }

    /// Rows of a linear generator at `times` for the clipped phase of `params`
    /// (for the trajectory distribution). Returns (pos rows, vel rows, ncols).
    pub(crate) fn linear_rows_at<E: LinearRows>(
        &self,
        e: &E,
        params: &[f64],
        init_time: f64,
        times: &[f64],
    ) -> (Vec<f64>, Vec<f64>, usize) {
        let (tau, delay) = self.phase_of(params);
        let ctx = e.context(tau, delay, init_time);
        let nc = e.ncols();
        let mut pos = vec![0.0; times.len() * nc];
        let mut vel = vec![0.0; times.len() * nc];
        for (i, &t) in times.iter().enumerate() {
            e.rows(
                &ctx,
                t,
                &mut pos[i * nc..(i + 1) * nc],
                &mut vel[i * nc..(i + 1) * nc],
            );
        }
        (pos, vel, nc)
    }
}

/// A trajectory on a time grid, as returned by [`MovementPrimitive::trajectory`].
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Degrees of freedom (row length of `pos` and `vel`).
    pub num_dof: usize,
    /// Absolute times in seconds, `[T]`.
    pub times: Vec<f64>,
    /// Positions `[T, num_dof]`, time-major.
    pub pos: Vec<f64>,
    /// Velocities `[T, num_dof]` in units per second.
    pub vel: Vec<f64>,
}

impl Trajectory {
    /// Number of time points T.
    pub fn num_times(&self) -> usize {
        self.times.len()
    }

    /// Positions of all DoF at time index `i`.
    pub fn pos_at(&self, i: usize) -> &[f64] {
        &self.pos[i * self.num_dof..(i + 1) * self.num_dof]
    }

    /// Velocities of all DoF at time index `i`.
    pub fn vel_at(&self, i: usize) -> &[f64] {
        &self.vel[i * self.num_dof..(i + 1) * self.num_dof]
    }
}

struct BatchArgs<'a> {
    params: &'a [f64],
    init_time: f64,
    init_pos: &'a [f64],
    init_vel: &'a [f64],
    times: &'a [f64],
    pos_out: &'a mut [f64],
    vel_out: &'a mut [f64],
    batch: usize,
}

/// Fills the coefficients of DoF group `g` and returns its position offsets and size.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn fill_coeffs<E: LinearRows>(
    e: &E,
    ctx: &E::Ctx,
    weights: &[f64],
    wpd: usize,
    y0: &[f64],
    v0: &[f64],
    g: usize,
    coeff: &mut [Lanes; MAX_COLS],
) -> (Lanes, usize) {
    let nc = e.ncols();
    let lane0 = g * LANES;
    let lanes = LANES.min(y0.len() - lane0);
    let mut off = [0.0; LANES];
    let mut tmp = [0.0; MAX_COLS];
    for c in coeff[..nc].iter_mut() {
        *c = [0.0; LANES];
    }
    for l in 0..lanes {
        let dof = lane0 + l;
        e.coeffs(
            ctx,
            &weights[dof * wpd..(dof + 1) * wpd],
            y0[dof],
            v0[dof],
            &mut tmp,
        );
        for (c, &v) in coeff[..nc].iter_mut().zip(&tmp[..nc]) {
            c[l] = v;
        }
        off[l] = e.pos_offset(y0[dof]);
    }
    (off, lanes)
}

struct LinearBatch<'a, E> {
    mp: &'a MovementPrimitive,
    e: &'a E,
    a: BatchArgs<'a>,
}

impl<E: LinearRows> Kernel for LinearBatch<'_, E> {
    type Output = ();

    #[inline(always)]
    fn run<const FMA: bool>(self) {
        let LinearBatch { mp, e, a } = self;
        let d = mp.num_dof;
        let np = mp.num_params();
        let nph = mp.num_phase_params;
        let wpd = mp.weights_per_dof;
        let nt = a.times.len();
        let nc = e.ncols();
        let groups = d.div_ceil(LANES);
        let per = nt * d;
        let mut coeff = [[0.0; LANES]; MAX_COLS];
        let fixed = mp.phase_fixed();

        if fixed
            && e.cache_valid(a.init_time, mp.delay)
            && a.times == mp.grid.as_slice()
            && let Some(cache) = e.cache()
        {
            {
                let ctx = e.context(mp.tau, mp.delay, a.init_time);
                for b in 0..a.batch {
                    let w = &a.params[b * np + nph..(b + 1) * np];
                    let y0 = &a.init_pos[b * d..(b + 1) * d];
                    let v0 = &a.init_vel[b * d..(b + 1) * d];
                    let po = &mut a.pos_out[b * per..(b + 1) * per];
                    let vo = &mut a.vel_out[b * per..(b + 1) * per];
                    for g in 0..groups {
                        let (off, lanes) = fill_coeffs(e, &ctx, w, wpd, y0, v0, g, &mut coeff);
                        kernel::linear_rows::<FMA>(
                            &cache.pos,
                            &cache.vel,
                            nc,
                            nt,
                            &coeff,
                            &off,
                            lanes,
                            po,
                            vo,
                            d,
                            g * LANES,
                            0,
                        );
                    }
                }
                return;
            }
        }

        let mut rp = [0.0; CHUNK * MAX_COLS];
        let mut rv = [0.0; CHUNK * MAX_COLS];
        if fixed {
            let ctx = e.context(mp.tau, mp.delay, a.init_time);
            for t0 in (0..nt).step_by(CHUNK) {
                let n = CHUNK.min(nt - t0);
                for i in 0..n {
                    e.rows(
                        &ctx,
                        a.times[t0 + i],
                        &mut rp[i * nc..(i + 1) * nc],
                        &mut rv[i * nc..(i + 1) * nc],
                    );
                }
                for b in 0..a.batch {
                    let w = &a.params[b * np + nph..(b + 1) * np];
                    let y0 = &a.init_pos[b * d..(b + 1) * d];
                    let v0 = &a.init_vel[b * d..(b + 1) * d];
                    let po = &mut a.pos_out[b * per..(b + 1) * per];
                    let vo = &mut a.vel_out[b * per..(b + 1) * per];
                    for g in 0..groups {
                        let (off, lanes) = fill_coeffs(e, &ctx, w, wpd, y0, v0, g, &mut coeff);
                        kernel::linear_rows::<FMA>(
                            &rp,
                            &rv,
                            nc,
                            n,
                            &coeff,
                            &off,
                            lanes,
                            po,
                            vo,
                            d,
                            g * LANES,
                            t0,
                        );
                    }
                }
            }
        } else {
            for b in 0..a.batch {
                let p = &a.params[b * np..(b + 1) * np];
                let (tau, delay) = mp.phase_of(p);
                let ctx = e.context(tau, delay, a.init_time);
                let w = &p[nph..];
                let y0 = &a.init_pos[b * d..(b + 1) * d];
                let v0 = &a.init_vel[b * d..(b + 1) * d];
                let po = &mut a.pos_out[b * per..(b + 1) * per];
                let vo = &mut a.vel_out[b * per..(b + 1) * per];
                for t0 in (0..nt).step_by(CHUNK) {
                    let n = CHUNK.min(nt - t0);
                    for i in 0..n {
                        e.rows(
                            &ctx,
                            a.times[t0 + i],
                            &mut rp[i * nc..(i + 1) * nc],
                            &mut rv[i * nc..(i + 1) * nc],
                        );
                    }
                    for g in 0..groups {
                        let (off, lanes) = fill_coeffs(e, &ctx, w, wpd, y0, v0, g, &mut coeff);
                        kernel::linear_rows::<FMA>(
                            &rp,
                            &rv,
                            nc,
                            n,
                            &coeff,
                            &off,
                            lanes,
                            po,
                            vo,
                            d,
                            g * LANES,
                            t0,
                        );
                    }
                }
            }
        }
    }
}

struct DmpBatch<'a> {
    mp: &'a MovementPrimitive,
    e: &'a Dmp,
    a: BatchArgs<'a>,
}

/// Trajectories integrated together when they share τ and delay.
const DMP_INTERLEAVE: usize = 4;

/// Per-call scratch of the DMP evaluation (on the stack, initialised once per call).
struct DmpScratch {
    weights: [Lanes; DMP_INTERLEAVE * MAX_BASIS],
    rows: [f64; CHUNK * MAX_BASIS],
    ds: [f64; CHUNK],
}

impl DmpBatch<'_> {
    /// Integrates trajectories `b0 .. b0 + S`, which share τ and delay (fixed phase), or
    /// the single trajectory `b0` (S = 1) with its own.
    #[inline(always)]
    fn block<const FMA: bool, const S: usize>(
        &self,
        b0: usize,
        pos_out: &mut [f64],
        vel_out: &mut [f64],
        cache: Option<&DmpCache>,
        scratch: &mut DmpScratch,
    ) {
        let DmpBatch { mp, e, a } = self;
        let d = mp.num_dof;
        let np = mp.num_params();
        let nph = mp.num_phase_params;
        let wpd = mp.weights_per_dof;
        let k = e.learned;
        let nt = a.times.len();
        let per = nt * d;
        let (tau, delay) = mp.phase_of(&a.params[b0 * np..(b0 + 1) * np]);
        let (alpha, beta) = (e.alpha, e.beta());
        let DmpScratch { weights, rows, ds } = scratch;
        for g in 0..d.div_ceil(LANES) {
            let lane0 = g * LANES;
            let lanes = LANES.min(d - lane0);
            let mut states: [DmpState; S] = std::array::from_fn(|_| DmpState {
                y: [0.0; LANES],
                v: [0.0; LANES],
                g: [0.0; LANES],
            });
            for (s, state) in states.iter_mut().enumerate() {
                let b = b0 + s;
                let wts = &a.params[b * np + nph..(b + 1) * np];
                let w = &mut weights[s * k..(s + 1) * k];
                for c in w.iter_mut() {
                    *c = [0.0; LANES];
                }
                for l in 0..lanes {
                    let dof = lane0 + l;
                    let pw = &wts[dof * wpd..(dof + 1) * wpd];
                    for (c, &v) in w.iter_mut().zip(&pw[..k]) {
                        c[l] = v;
                    }
                    state.g[l] = e.goal_scale * pw[k];
                    state.y[l] = a.init_pos[b * d + dof];
                    state.v[l] = tau * a.init_vel[b * d + dof];
                }
            }
            let mut pos_it = pos_out[b0 * per..(b0 + S) * per].chunks_exact_mut(per);
            let mut vel_it = vel_out[b0 * per..(b0 + S) * per].chunks_exact_mut(per);
            let mut po: [&mut [f64]; S] = std::array::from_fn(|_| pos_it.next().expect("S rows"));
            let mut vo: [&mut [f64]; S] = std::array::from_fn(|_| vel_it.next().expect("S rows"));
            if let Some(cache) = cache {
                kernel::dmp_steps::<FMA, S>(
                    &mut states,
                    &cache.rows,
                    &cache.ds,
                    k,
                    nt,
                    &weights[..],
                    alpha,
                    beta,
                    1.0 / tau,
                    lanes,
                    &mut po,
                    &mut vo,
                    d,
                    lane0,
                    0,
                );
            } else {
                for t0 in (0..nt).step_by(CHUNK) {
                    let n = CHUNK.min(nt - t0);
                    for i in 0..n {
                        ds[i] = e.step_row(
                            a.times,
                            t0 + i,
                            a.init_time,
                            tau,
                            delay,
                            &mut rows[i * k..(i + 1) * k],
                        );
                    }
                    kernel::dmp_steps::<FMA, S>(
                        &mut states,
                        &rows[..],
                        &ds[..],
                        k,
                        n,
                        &weights[..],
                        alpha,
                        beta,
                        1.0 / tau,
                        lanes,
                        &mut po,
                        &mut vo,
                        d,
                        lane0,
                        t0,
                    );
                }
            }
        }
    }
}

impl Kernel for DmpBatch<'_> {
    type Output = ();

    #[inline(always)]
    fn run<const FMA: bool>(mut self) {
        let fixed = self.mp.phase_fixed();
        let cache = if fixed
            && self.a.init_time <= self.mp.delay
            && self.a.times == self.mp.grid.as_slice()
        {
            self.e.cache.as_ref()
        } else {
            None
        };
        let pos_out = std::mem::take(&mut self.a.pos_out);
        let vel_out = std::mem::take(&mut self.a.vel_out);
        let mut scratch = DmpScratch {
            weights: [[0.0; LANES]; DMP_INTERLEAVE * MAX_BASIS],
            rows: [0.0; CHUNK * MAX_BASIS],
            ds: [0.0; CHUNK],
        };
        let mut b = 0;
        if fixed {
            while b + DMP_INTERLEAVE <= self.a.batch {
                self.block::<FMA, DMP_INTERLEAVE>(b, pos_out, vel_out, cache, &mut scratch);
                b += DMP_INTERLEAVE;
            }
        }
        while b < self.a.batch {
            self.block::<FMA, 1>(b, pos_out, vel_out, cache, &mut scratch);
            b += 1;
        }
    }
}
