//! The trajectory distribution induced by a Gaussian over the weights.
//!
//! ProMP and ProDMP positions and velocities are affine in the weights (and goals) once τ,
//! the delay and the initial state are fixed: y = m + A θ. A Gaussian θ ~ N(μ, Σ) therefore
//! gives a Gaussian trajectory N(m + A μ, A Σ Aᵀ) over all time points and DoF jointly.
//! Rows and columns of the covariances are ordered like the positions, time-major:
//! index t · num_dof + d.
//!
//! τ and the delay are taken from the mean parameter vector (clipped) and treated as
//! fixed; `weight_cov` covers only the weight (and goal) part of the parameters, in the
//! same DoF-major order. Unlike the reference, no regulariser is added to the covariance;
//! the log-likelihood adds an explicit observation-noise variance instead, as in the
//! ProMP model y = A w + ε, ε ~ N(0, σ² I).

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};

use crate::builders::Engine;
use crate::error::MpError;
use crate::primitive::MovementPrimitive;
use crate::shared::{LinearRows, rows_at};

/// Mean and covariance of positions and velocities over time and DoF.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryDistribution {
    num_times: usize,
    num_dof: usize,
    pos_mean: Vec<f64>,
    vel_mean: Vec<f64>,
    pos_cov: Vec<f64>,
    vel_cov: Vec<f64>,
}

impl TrajectoryDistribution {
    /// Number of time points T.
    pub fn num_times(&self) -> usize {
        self.num_times
    }

    /// Number of degrees of freedom.
    pub fn num_dof(&self) -> usize {
        self.num_dof
    }

    /// Mean positions `[T, num_dof]`.
    pub fn pos_mean(&self) -> &[f64] {
        &self.pos_mean
    }

    /// Mean velocities `[T, num_dof]` in units per second.
    pub fn vel_mean(&self) -> &[f64] {
        &self.vel_mean
    }

    /// Position covariance `[T·num_dof, T·num_dof]`, row-major, time-major index order.
    pub fn pos_cov(&self) -> &[f64] {
        &self.pos_cov
    }

    /// Velocity covariance `[T·num_dof, T·num_dof]` in (units/s)².
    pub fn vel_cov(&self) -> &[f64] {
        &self.vel_cov
    }

    /// Position standard deviations `[T, num_dof]` (square roots of the covariance diagonal).
    pub fn pos_std(&self) -> Vec<f64> {
        let n = self.num_times * self.num_dof;
        (0..n)
            .map(|i| self.pos_cov[i * n + i].max(0.0).sqrt())
            .collect()
    }

    /// Log-density of observed positions `[T, num_dof]` under N(mean, cov + σ² I) with the
    /// observation-noise variance `obs_noise_var` = σ² ≥ 0 (in units²).
    pub fn log_likelihood(&self, observed_pos: &[f64], obs_noise_var: f64) -> Result<f64, MpError> {
        let n = self.num_times * self.num_dof;
        if observed_pos.len() != n {
            return Err(MpError::LengthMismatch {
                name: "observed_pos",
                expected: n,
                actual: observed_pos.len(),
            });
        }
        if let Some((index, &value)) = observed_pos
            .iter()
            .enumerate()
            .find(|(_, v)| !v.is_finite())
        {
            return Err(MpError::NonFiniteInput {
                name: "observed_pos",
                index,
                value,
            });
        }
        if !(obs_noise_var.is_finite() && obs_noise_var >= 0.0) {
            return Err(MpError::Negative {
                name: "obs_noise_var",
                value: obs_noise_var,
            });
        }
        let cov = Mat::from_fn(n, n, |i, j| {
            self.pos_cov[i * n + j] + if i == j { obs_noise_var } else { 0.0 }
        });
        let llt = cov
            .llt(Side::Lower)
            .map_err(|_| MpError::NotPositiveDefinite { name: "pos_cov" })?;
        let r = Mat::from_fn(n, 1, |i, _| observed_pos[i] - self.pos_mean[i]);
        let mut x = r.clone();
        llt.solve_in_place(&mut x);
        let quad: f64 = (0..n).map(|i| r[(i, 0)] * x[(i, 0)]).sum();
        let l = llt.L();
        let log_det: f64 = 2.0 * (0..n).map(|i| l[(i, i)].ln()).sum::<f64>();
        Ok(-0.5 * (quad + log_det + n as f64 * (2.0 * std::f64::consts::PI).ln()))
    }
}

impl MovementPrimitive {
    /// The Gaussian trajectory distribution of a ProMP or ProDMP for weights (and goals)
    /// θ ~ N(μ, Σ).
    ///
    /// `param_mean`: a full parameter vector `[num_params]`, its τ/delay (clipped) are held
    /// fixed and its weights are μ; `weight_cov`: Σ, `[nw, nw]` row-major with
    /// nw = `num_dof · weights_per_dof`; `init_pos`, `init_vel`: `[num_dof]` at `init_time`;
    /// `times`: `[T]` absolute seconds. DMPs return [`MpError::DistributionUnsupported`].
    #[allow(clippy::too_many_arguments)]
    pub fn trajectory_distribution(
        &self,
        param_mean: &[f64],
        weight_cov: &[f64],
        init_time: f64,
        init_pos: &[f64],
        init_vel: &[f64],
        times: &[f64],
    ) -> Result<TrajectoryDistribution, MpError> {
        let nw = self.num_dof() * self.weights_per_dof();
        if weight_cov.len() != nw * nw {
            return Err(MpError::LengthMismatch {
                name: "weight_cov",
                expected: nw * nw,
                actual: weight_cov.len(),
            });
        }
        if let Some((index, &value)) = weight_cov.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(MpError::NonFiniteInput {
                name: "weight_cov",
                index,
                value,
            });
        }
        let (nt, d) = (times.len(), self.num_dof());
        let mut pos_mean = vec![0.0; nt * d];
        let mut vel_mean = vec![0.0; nt * d];
        self.trajectory_into(
            param_mean,
            init_time,
            init_pos,
            init_vel,
            times,
            &mut pos_mean,
            &mut vel_mean,
        )?;
        let (pos_cov, vel_cov) = match &self.engine {
            Engine::ProMp(e) => self.covariances(e, param_mean, weight_cov, init_time, times),
            Engine::ProDmp(e) => self.covariances(e, param_mean, weight_cov, init_time, times),
            Engine::Dmp(_) => return Err(MpError::DistributionUnsupported),
        };
        Ok(TrajectoryDistribution {
            num_times: nt,
            num_dof: d,
            pos_mean,
            vel_mean,
            pos_cov,
            vel_cov,
        })
    }

    fn covariances<E: LinearRows>(
        &self,
        e: &E,
        param_mean: &[f64],
        weight_cov: &[f64],
        init_time: f64,
        times: &[f64],
    ) -> (Vec<f64>, Vec<f64>) {
        let (tau, delay) = self.layout.phase_of(param_mean);
        let (rows_pos, rows_vel) = rows_at(e, times, tau, delay, init_time);
        let nc = e.ncols();
        let (nt, d, wpd) = (times.len(), self.num_dof(), self.weights_per_dof());
        let columns: Vec<(usize, f64)> = (0..wpd).map(|k| e.weight_columns(k)).collect();
        // Rows restricted to the weight columns, scaled: the per-DoF block of A.
        let weight_rows = |rows: &[f64]| -> Vec<f64> {
            (0..nt)
                .flat_map(|t| columns.iter().map(move |&(c, sc)| rows[t * nc + c] * sc))
                .collect()
        };
        (
            block_covariance(&weight_rows(&rows_pos), weight_cov, nt, d, wpd),
            block_covariance(&weight_rows(&rows_vel), weight_cov, nt, d, wpd),
        )
    }
}

/// A Σ Aᵀ for A = I_D ⊗ R (R: `[nt, wpd]`), exploiting the block structure: block (d, d′)
/// of the result is R Σ_{dd′} Rᵀ, written in the time-major order t·D + d. Only d′ ≥ d is
/// computed; the rest follows by symmetry.
fn block_covariance(r: &[f64], sigma: &[f64], nt: usize, d: usize, wpd: usize) -> Vec<f64> {
    let n = nt * d;
    let nw = d * wpd;
    let mut out = vec![0.0; n * n];
    let mut m = vec![0.0; nt * wpd];
    for a in 0..d {
        for b in a..d {
            // m = R Σ_ab, Σ_ab[k][k2] = sigma[(a·wpd + k)·nw + b·wpd + k2].
            for t in 0..nt {
                let rt = &r[t * wpd..(t + 1) * wpd];
                let mt = &mut m[t * wpd..(t + 1) * wpd];
                mt.fill(0.0);
                for (k, &rk) in rt.iter().enumerate() {
                    let srow =
                        &sigma[(a * wpd + k) * nw + b * wpd..(a * wpd + k) * nw + (b + 1) * wpd];
                    for (mv, &sv) in mt.iter_mut().zip(srow) {
                        *mv += rk * sv;
                    }
                }
            }
            for t in 0..nt {
                let mt = &m[t * wpd..(t + 1) * wpd];
                for t2 in 0..nt {
                    let r2 = &r[t2 * wpd..(t2 + 1) * wpd];
                    let v: f64 = mt.iter().zip(r2).map(|(x, y)| x * y).sum();
                    let (i, j) = (t * d + a, t2 * d + b);
                    out[i * n + j] = v;
                    out[j * n + i] = v;
                }
            }
        }
    }
    out
}
