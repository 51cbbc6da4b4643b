//! DMP: ÿ = α(β(g − y) − ẏ) + x(s) Σ_k φ_k(x(s)) w_k in scaled time s = (t − delay)/τ
//! (clipped at 0), β = α/4, with the exponential phase x = exp(−α_z s) and the normalised
//! RBF basis on x.
//!
//! Integration is semi-implicit Euler on the output grid, exactly as MP_PyTorch does it:
//! v₀ = τ ẏ₀; for each step from t_{i−1} to t_i (t₋₁ = init_time) with Δs = s(t_i) −
//! s(t_{i−1}), the acceleration is taken from the state and phase at t_{i−1}, then
//! v += Δs · acc and y += Δs · v; y and v/τ are reported at t_i. Before the delay Δs = 0,
//! so the state is held. A first time point equal to `init_time` reports the initial state.

use crate::basis::NormalizedRbf;
use crate::phase;
use crate::shared::MAX_BASIS;

/// A built DMP (internal; reached through [`crate::MovementPrimitive`]).
#[derive(Clone, Debug)]
pub(crate) struct Dmp {
    pub basis: NormalizedRbf,
    pub first: usize,
    pub learned: usize,
    pub alpha: f64,
    pub alpha_phase: f64,
    pub weight_scale: f64,
    pub goal_scale: f64,
    /// Forcing rows and Δs on the default grid when τ and delay are fixed.
    pub cache: Option<DmpCache>,
}

/// Forcing rows (`learned` wide, at the previous time of each step) and scaled-time
/// increments on the default grid, for a start at time 0 (or any start not after the delay).
#[derive(Clone, Debug)]
pub(crate) struct DmpCache {
    pub rows: Vec<f64>,
    pub ds: Vec<f64>,
}

impl Dmp {
    /// β = α/4 (critical damping).
    pub fn beta(&self) -> f64 {
        self.alpha / 4.0
    }

    /// Forcing basis s_w · x(s) φ_k(x(s)) of the learned functions at scaled time `s`.
    #[inline(always)]
    pub fn forcing_row(&self, s: f64, out: &mut [f64]) {
        let x = phase::exponential(s, self.alpha_phase);
        let mut phi = [0.0; MAX_BASIS];
        self.basis.eval(x, &mut phi);
        let scale = self.weight_scale * x;
        for (o, &p) in out[..self.learned]
            .iter_mut()
            .zip(&phi[self.first..self.first + self.learned])
        {
            *o = scale * p;
        }
    }

    /// Forcing row of step `i` and its Δs, for output times `times` after `init_time`.
    #[inline(always)]
    pub fn step_row(
        &self,
        times: &[f64],
        i: usize,
        init_time: f64,
        tau: f64,
        delay: f64,
        row: &mut [f64],
    ) -> f64 {
        let prev = if i == 0 { init_time } else { times[i - 1] };
        let s_prev = phase::scaled_time(prev, tau, delay);
        let s_cur = phase::scaled_time(times[i], tau, delay);
        self.forcing_row(s_prev, row);
        s_cur - s_prev
    }

    /// Builds the default-grid cache for fixed τ and delay.
    pub fn build_cache(&self, grid: &[f64], tau: f64, delay: f64) -> DmpCache {
        let k = self.learned;
        let mut rows = vec![0.0; grid.len() * k];
        let mut ds = vec![0.0; grid.len()];
        for i in 0..grid.len() {
            ds[i] = self.step_row(grid, i, 0.0, tau, delay, &mut rows[i * k..(i + 1) * k]);
        }
        DmpCache { rows, ds }
    }
}
