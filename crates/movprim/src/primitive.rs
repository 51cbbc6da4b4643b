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

use crate::batch::{self, BatchArgs};
use crate::builders::{self, Engine};
use crate::check::check_len;
use crate::config::MpConfig;
use crate::error::MpError;
use crate::shared::Layout;
pub use crate::shared::MAX_BASIS;

impl MpConfig {
    /// Validates the configuration and precomputes everything that does not depend on the
    /// parameters (basis centres and widths, ProDMP integrals, the basis matrix on the
    /// default time grid when τ and the delay are fixed).
    pub fn build(&self) -> Result<MovementPrimitive, MpError> {
        MovementPrimitive::new(self.clone())
    }
}

/// A built movement primitive: immutable, `Send + Sync`, evaluated without allocation.
///
/// Build one with [`MpConfig::build`]. See the [module docs](crate::primitive) for the
/// parameter layout and shapes.
#[derive(Clone, Debug)]
pub struct MovementPrimitive {
    config: MpConfig,
    pub(crate) layout: Layout,
    pub(crate) engine: Engine,
}

impl MovementPrimitive {
    pub(crate) fn new(config: MpConfig) -> Result<Self, MpError> {
        let (layout, engine) = builders::build(&config)?;
        Ok(Self {
            config,
            layout,
            engine,
        })
    }

    /// The configuration this primitive was built from.
    pub fn config(&self) -> &MpConfig {
        &self.config
    }

    /// Length of a parameter vector: learned τ, learned delay, then the weights DoF-major
    /// (plus the goal per DoF for DMP/ProDMP). Box pushing (ProMP, 7 DoF × 5) has 35.
    pub fn num_params(&self) -> usize {
        self.layout.num_params()
    }

    /// Number of degrees of freedom.
    pub fn num_dof(&self) -> usize {
        self.layout.num_dof
    }

    /// Number of learned phase parameters at the front of the parameter vector (0, 1 or 2).
    pub fn num_phase_params(&self) -> usize {
        self.layout.num_phase_params
    }

    /// Parameters per DoF after the phase parameters (weights, plus the goal for DMP/ProDMP).
    pub fn weights_per_dof(&self) -> usize {
        self.layout.weights_per_dof
    }

    /// Whether τ is the first parameter.
    pub fn learns_tau(&self) -> bool {
        self.layout.learn_tau
    }

    /// Whether the delay is a parameter (after τ when both are learned).
    pub fn learns_delay(&self) -> bool {
        self.layout.learn_delay
    }

    /// Bounds of the learned τ in seconds (the task's, or [2dt, duration]).
    pub fn tau_bounds(&self) -> (f64, f64) {
        self.layout.tau_bounds
    }

    /// Bounds of the learned delay in seconds (the task's, or [0, duration − 2dt]).
    pub fn delay_bounds(&self) -> (f64, f64) {
        self.layout.delay_bounds
    }

    /// Episode duration in seconds.
    pub fn duration(&self) -> f64 {
        self.layout.duration
    }

    /// Control time step in seconds.
    pub fn dt(&self) -> f64 {
        self.layout.dt
    }

    /// Number of points T of the default time grid.
    pub fn num_times(&self) -> usize {
        self.layout.grid.len()
    }

    /// The default time grid dt, 2dt, …, duration (exactly `duration · i / T`), for a start at
    /// time 0. Evaluating exactly on it uses the pre-computed basis when τ/delay are fixed.
    pub fn default_times(&self) -> &[f64] {
        &self.layout.grid
    }

    /// Writes the default grid shifted by `init_time` into `out` (length [`Self::num_times`]).
    pub fn times_into(&self, init_time: f64, out: &mut [f64]) -> Result<(), MpError> {
        check_len("out", out, self.layout.grid.len())?;
        for (o, &g) in out.iter_mut().zip(&self.layout.grid) {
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
        if self.layout.learn_tau {
            (lower[i], upper[i]) = self.layout.tau_bounds;
            i += 1;
        }
        if self.layout.learn_delay {
            (lower[i], upper[i]) = self.layout.delay_bounds;
        }
        (lower, upper)
    }

    /// Copies `params` into `out` with τ and delay clipped to their bounds.
    pub fn clip_params(&self, params: &[f64], out: &mut [f64]) -> Result<(), MpError> {
        check_len("params", params, self.num_params())?;
        check_len("out", out, self.num_params())?;
        out.copy_from_slice(params);
        let mut i = 0;
        if self.layout.learn_tau {
            out[i] = out[i].clamp(self.layout.tau_bounds.0, self.layout.tau_bounds.1);
            i += 1;
        }
        if self.layout.learn_delay {
            out[i] = out[i].clamp(self.layout.delay_bounds.0, self.layout.delay_bounds.1);
        }
        Ok(())
    }

    /// The raw (unclipped) learned τ of `params`, or the fixed τ. NaN if `params` is too
    /// short to hold it, so that a validity check on the result fails.
    pub fn tau(&self, params: &[f64]) -> f64 {
        if self.layout.learn_tau {
            params.first().copied().unwrap_or(f64::NAN)
        } else {
            self.layout.tau
        }
    }

    /// The raw (unclipped) learned delay of `params`, or the fixed delay. NaN if `params`
    /// is too short to hold it.
    pub fn delay(&self, params: &[f64]) -> f64 {
        if self.layout.learn_delay {
            params
                .get(usize::from(self.layout.learn_tau))
                .copied()
                .unwrap_or(f64::NAN)
        } else {
            self.layout.delay
        }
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
        let batch = batch::validate(
            &self.layout,
            &self.engine,
            params,
            init_time,
            init_pos,
            init_vel,
            times,
            pos_out,
            vel_out,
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
        batch::run(&self.layout, &self.engine, args);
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
        let nt = self.layout.grid.len();
        let mut times = vec![0.0; nt];
        self.times_into(init_time, &mut times)?;
        let mut pos = vec![0.0; nt * self.layout.num_dof];
        let mut vel = vec![0.0; nt * self.layout.num_dof];
        self.trajectory_into(
            params, init_time, init_pos, init_vel, &times, &mut pos, &mut vel,
        )?;
        Ok(Trajectory {
            num_dof: self.layout.num_dof,
            times,
            pos,
            vel,
        })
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
