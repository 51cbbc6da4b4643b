//! The DMP in the formulation of Neural Dynamic Policies (NDP, Bahl et al. 2020), the
//! DMP that NDP integrates inside its policy network over one segment of T environment
//! steps.
//!
//! It differs from the standard DMP of [`crate::MovementPrimitive`] in four ways, each of
//! which changes the trajectory, which is why it is a type of its own rather than a
//! setting of [`crate::DmpConfig`]:
//! - time: τ = 1 and one segment is one DMP time unit; each of the T steps is integrated
//!   with l Euler sub-steps, dt = 1/(T·l);
//! - phase: the canonical system is integrated by Euler too, x₀ = 1, x ← x − a_x x dt, so
//!   after j sub-steps x_j = (1 − a_x dt)^j rather than exp(−a_x j dt);
//! - forcing: RBFs ψ_k(x) = exp(−h_k (x − c_k)²) with centres c_k = exp(−a_x k/(N − 1))
//!   and widths h_k = N^1.5/(c_k a_x), and f = (Σ_k w_k ψ_k / Σ_k ψ_k) · x · (g − y₀), so
//!   the forcing scales with the distance to the goal;
//! - integrator: explicit Euler, z₀ = ẏ₀ (in DMP time), ż = α(β(g − y) − z) + f from the
//!   state before the update, then y += z dt and z += ż dt (the position moves with the
//!   old velocity), β = α/4.
//!
//! Velocities at the interface are in units per second: with a segment of D seconds
//! ([`NdpDmpConfig::segment_duration`]), z₀ = ẏ₀·D and the reported velocity is z/D. The
//! default D = 1 makes seconds and DMP time the same.

use serde::{Deserialize, Serialize};

use crate::check::{check_finite, check_len, positive};
use crate::error::MpError;
use crate::shared::MAX_BASIS;

/// Settings of the NDP-formulation DMP. Defaults are NDP's (`ndp.md`): N = 5, T = 5,
/// l = 8, α = 25, a_x = 1, and a segment of one time unit.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct NdpDmpConfig {
    /// Basis functions per DoF, N ≥ 2 (the centres are spaced by k/(N − 1)). Default 5.
    pub num_basis: usize,
    /// Environment steps per segment, T: positions and velocities are reported at the end
    /// of each. Default 5.
    pub segment_steps: usize,
    /// Euler sub-steps per environment step, l. Default 8.
    pub substeps: usize,
    /// Spring constant α of the transformation system; β = α/4 (critical damping).
    /// Default 25.
    pub alpha: f64,
    /// Decay a_x of the canonical system (per DMP time unit). Default 1.
    pub alpha_phase: f64,
    /// Seconds of one segment, D, used only to convert velocities between seconds and DMP
    /// time (z = ẏ·D). Default 1 (velocities in DMP time).
    pub segment_duration: f64,
}

impl Default for NdpDmpConfig {
    fn default() -> Self {
        Self {
            num_basis: 5,
            segment_steps: 5,
            substeps: 8,
            alpha: 25.0,
            alpha_phase: 1.0,
            segment_duration: 1.0,
        }
    }
}

impl NdpDmpConfig {
    /// Validates the settings and precomputes the basis centres and widths.
    pub fn build(&self) -> Result<NdpDmp, MpError> {
        NdpDmp::new(self.clone())
    }
}

/// A built NDP-formulation DMP: stateless, evaluates any number of DoFs per call.
#[derive(Clone, Debug)]
pub struct NdpDmp {
    config: NdpDmpConfig,
    centres: Vec<f64>,
    widths: Vec<f64>,
    dt: f64,
}

impl NdpDmp {
    /// Validates `config` (counts at least 1, N in 2..=[`MAX_BASIS`], positive finite
    /// constants) and precomputes c_k and h_k.
    pub fn new(config: NdpDmpConfig) -> Result<Self, MpError> {
        let n = config.num_basis;
        if n < 2 {
            return Err(MpError::TooFewBasisFunctions {
                num_basis: n,
                min: 2,
            });
        }
        if n > MAX_BASIS {
            return Err(MpError::TooManyBasisFunctions {
                total: n,
                max: MAX_BASIS,
            });
        }
        if config.segment_steps == 0 {
            return Err(MpError::ZeroCount {
                name: "segment_steps",
            });
        }
        if config.substeps == 0 {
            return Err(MpError::ZeroCount { name: "substeps" });
        }
        positive("alpha", config.alpha)?;
        let ax = positive("alpha_phase", config.alpha_phase)?;
        positive("segment_duration", config.segment_duration)?;
        let centres: Vec<f64> = (0..n)
            .map(|k| (-ax * k as f64 / (n as f64 - 1.0)).exp())
            .collect();
        let widths = centres
            .iter()
            .map(|c| (n as f64).powf(1.5) / (c * ax))
            .collect();
        let dt = 1.0 / (config.segment_steps * config.substeps) as f64;
        Ok(Self {
            config,
            centres,
            widths,
            dt,
        })
    }

    /// The settings it was built from.
    pub fn config(&self) -> &NdpDmpConfig {
        &self.config
    }

    /// Basis functions per DoF, N (the weights per DoF).
    pub fn num_basis(&self) -> usize {
        self.config.num_basis
    }

    /// Environment steps per segment, T (the reported time points per DoF).
    pub fn segment_steps(&self) -> usize {
        self.config.segment_steps
    }

    /// Euler sub-steps of the whole segment, T·l.
    pub fn total_substeps(&self) -> usize {
        self.config.segment_steps * self.config.substeps
    }

    /// The Euler step in DMP time, dt = 1/(T·l).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// RBF centres c_k = exp(−a_x k/(N − 1)) on the phase, `[N]`.
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }

    /// RBF widths h_k = N^1.5/(c_k a_x), `[N]`.
    pub fn widths(&self) -> &[f64] {
        &self.widths
    }

    /// The phase after `substep` Euler steps of the canonical system, by running the
    /// recursion x ← x − a_x x dt from x₀ = 1 (the value the integrator uses at that
    /// sub-step).
    pub fn phase(&self, substep: usize) -> f64 {
        let mut x = 1.0;
        for _ in 0..substep {
            x -= self.config.alpha_phase * x * self.dt;
        }
        x
    }

    /// The forcing basis at phase `x`: `out[k] = ψ_k(x) x / Σ_i ψ_i(x)`, so that the
    /// forcing is f = (g − y₀) `Σ_k w_k out[k]`; `out` holds N values. If every ψ_k
    /// underflows to zero (a phase far outside the centres) the basis is zero.
    pub fn forcing_basis(&self, x: f64, out: &mut [f64]) -> Result<(), MpError> {
        check_len("out", out, self.config.num_basis)?;
        self.forcing_basis_unchecked(x, out);
        Ok(())
    }

    /// [`NdpDmp::forcing_basis`] into the first N entries of `out`.
    #[inline(always)]
    fn forcing_basis_unchecked(&self, x: f64, out: &mut [f64]) {
        let n = self.config.num_basis;
        let mut total = 0.0;
        for ((o, c), h) in out[..n].iter_mut().zip(&self.centres).zip(&self.widths) {
            let d = x - c;
            *o = (-h * d * d).exp();
            total += *o;
        }
        let scale = if total > 0.0 { x / total } else { 0.0 };
        for o in &mut out[..n] {
            *o *= scale;
        }
    }

    /// Integrates one segment for every DoF d: `y0`, `yd0` (units per second) and `goal`
    /// are `[dof]`, `weights` `[dof, N]` DoF-major; writes the positions and velocities
    /// (units per second) at the end of each of the T environment steps to `pos` and
    /// `vel`, `[T, dof]` time-major. Allocation-free.
    pub fn integrate_into(
        &self,
        y0: &[f64],
        yd0: &[f64],
        goal: &[f64],
        weights: &[f64],
        pos: &mut [f64],
        vel: &mut [f64],
    ) -> Result<(), MpError> {
        let dof = y0.len();
        if dof == 0 {
            return Err(MpError::ZeroCount { name: "y0" });
        }
        let (n, t_steps, l) = (
            self.config.num_basis,
            self.config.segment_steps,
            self.config.substeps,
        );
        check_len("yd0", yd0, dof)?;
        check_len("goal", goal, dof)?;
        check_len("weights", weights, dof * n)?;
        check_len("pos", pos, t_steps * dof)?;
        check_len("vel", vel, t_steps * dof)?;
        check_finite("y0", y0)?;
        check_finite("yd0", yd0)?;
        check_finite("goal", goal)?;
        check_finite("weights", weights)?;
        let (alpha, d_sec) = (self.config.alpha, self.config.segment_duration);
        let beta = alpha / 4.0;
        let dt = self.dt;
        let mut basis = [0.0; MAX_BASIS];
        for d in 0..dof {
            let w = &weights[d * n..(d + 1) * n];
            let (g, start) = (goal[d], y0[d]);
            let amplitude = g - start;
            let (mut x, mut y, mut z) = (1.0, start, yd0[d] * d_sec);
            for j in 0..t_steps * l {
                self.forcing_basis_unchecked(x, &mut basis);
                let f = amplitude * w.iter().zip(&basis).map(|(wk, b)| wk * b).sum::<f64>();
                let zdot = alpha * (beta * (g - y) - z) + f;
                y += z * dt;
                z += zdot * dt;
                x -= self.config.alpha_phase * x * dt;
                if (j + 1) % l == 0 {
                    let t = j / l;
                    pos[t * dof + d] = y;
                    vel[t * dof + d] = z / d_sec;
                }
            }
        }
        Ok(())
    }

    /// [`NdpDmp::integrate_into`] returning freshly allocated `(pos, vel)`, each
    /// `[T, dof]` time-major.
    pub fn integrate(
        &self,
        y0: &[f64],
        yd0: &[f64],
        goal: &[f64],
        weights: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>), MpError> {
        let len = self.config.segment_steps * y0.len();
        let (mut pos, mut vel) = (vec![0.0; len], vec![0.0; len]);
        self.integrate_into(y0, yd0, goal, weights, &mut pos, &mut vel)?;
        Ok((pos, vel))
    }
}
