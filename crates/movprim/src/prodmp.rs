//! ProDMP: the closed-form solution of the DMP
//! y″ + α y′ + (α²/4) y = (α²/4) g + x(s) Σ_k φ_k(x(s)) w_k in scaled time s.
//!
//! The homogeneous solutions are y₁ = e^{−αs/2} and y₂ = s e^{−αs/2}. The particular
//! solution is a linear combination of
//!
//! - weight basis B_k(s) = p₂(s) y₂(s) − p₁(s) y₁(s), with
//!   p₁(s) = ∫₀ˢ t e^{αt/2} x(t) φ_k(t) dt and p₂(s) = ∫₀ˢ e^{αt/2} x(t) φ_k(t) dt,
//!   pre-computed by the cumulative trapezoid rule on s = 0, Δ, 2Δ, … ≤ 6 with
//!   Δ = basis_dt/τ₀ and interpolated linearly;
//! - goal basis Q(s) = q₂ y₂ − q₁ y₁, q₁ = (αs/2 − 1) e^{αs/2} + 1,
//!   q₂ = (α/2)(e^{αs/2} − 1), i.e. 1 − (1 + αs/2) e^{−αs/2}.
//!
//! Their s-derivatives are p₂y₂′ − p₁y₁′ (the p′ terms cancel) and q₂y₂′ − q₁y₁′.
//! The initial position y₀ and velocity ẏ₀ at s₀ = s(init_time) are matched exactly by
//! adding c₁y₁ + c₂y₂ with (c₁, c₂) solving the 2×2 system of y₁, y₂ and their derivatives
//! at s₀ after subtracting the basis contribution there. Written out,
//!
//! y(s) = ξ₁(s) y₀ + ξ₂(s) τẏ₀ + Σ_j [B_j(s) − ξ₁(s) B_j(s₀) − ξ₂(s) B_j′(s₀)] θ_j,
//!
//! ξ₁ = (y₂′(s₀) y₁(s) − y₁′(s₀) y₂(s))/det, ξ₂ = (y₁(s₀) y₂(s) − y₂(s₀) y₁(s))/det,
//! det = y₁(s₀) y₂′(s₀) − y₂(s₀) y₁′(s₀) = y₁(s₀)², θ the scaled weights and goal. With
//! u = s − s₀ these simplify to ξ₁ = e^{−αu/2}(1 + αu/2) and ξ₂ = u e^{−αu/2}, which is how
//! they are evaluated: exactly, and without the underflow of det for late starts (the
//! reference interpolates y₁, y₂ on the grid and divides by det; on grid points the results
//! agree to rounding). Velocities per unit time are the s-derivative divided by τ.
//!
//! Beyond the pre-computed range (s > 6) the basis values are held at their last grid
//! point. By then the weight basis has decayed with the phase (≈ (4/α²) x(s) φ, x(6) =
//! e^{−18} for α_z = 3) and the goal basis is within (1 + 3α) e^{−3α} of 1, so the error
//! this introduces is below 1e-9 relative to the weights for the default settings.

use crate::basis::NormalizedRbf;
use crate::phase;
use crate::shared::{LinearRows, MAX_BASIS, MAX_COLS, RowCache};

/// Upper end of the pre-computation grid in scaled time.
pub(crate) const S_MAX: f64 = 6.0;
/// Largest stiffness whose pre-computed integrals (∝ e^{α S_MAX / 2}) stay far from overflow.
pub(crate) const ALPHA_MAX: f64 = 200.0;
/// Largest table size (grid points × columns) the pre-computation may allocate.
pub(crate) const MAX_TABLE_ENTRIES: usize = 2_000_000;

/// Pre-computed weight and goal basis (and their s-derivatives) on a uniform grid in s.
#[derive(Clone, Debug)]
pub(crate) struct Tables {
    pub inv_delta: f64,
    pub points: usize,
    /// Learned weights plus the goal column.
    pub cols: usize,
    pub pos: Vec<f64>,
    pub vel: Vec<f64>,
}

impl Tables {
    /// Number of grid points for spacing `delta`.
    pub fn points_for(delta: f64) -> usize {
        (S_MAX / delta + 1e-9).floor() as usize + 1
    }

    /// Pre-computes the tables for `learned` basis functions starting at `first` of `basis`.
    pub fn new(
        basis: &NormalizedRbf,
        first: usize,
        learned: usize,
        alpha: f64,
        alpha_phase: f64,
        delta: f64,
    ) -> Self {
        let points = Self::points_for(delta);
        let cols = learned + 1;
        let mut pos = vec![0.0; points * cols];
        let mut vel = vec![0.0; points * cols];
        let mut phi = [0.0; MAX_BASIS];
        let mut p1 = [0.0; MAX_BASIS];
        let mut p2 = [0.0; MAX_BASIS];
        let mut prev1 = [0.0; MAX_BASIS];
        let mut prev2 = [0.0; MAX_BASIS];
        let half = 0.5 * alpha;
        for j in 0..points {
            let s = j as f64 * delta;
            let x = phase::exponential(s, alpha_phase);
            let e = (half * s).exp();
            basis.eval(x, &mut phi);
            let y1 = (-half * s).exp();
            let y2 = s * y1;
            let dy1 = -half * y1;
            let dy2 = -half * y2 + y1;
            let row_p = &mut pos[j * cols..(j + 1) * cols];
            let row_v = &mut vel[j * cols..(j + 1) * cols];
            for k in 0..learned {
                let f = e * x * phi[first + k];
                let d1 = s * f;
                let d2 = f;
                if j > 0 {
                    p1[k] += 0.5 * delta * (prev1[k] + d1);
                    p2[k] += 0.5 * delta * (prev2[k] + d2);
                }
                prev1[k] = d1;
                prev2[k] = d2;
                row_p[k] = p2[k] * y2 - p1[k] * y1;
                row_v[k] = p2[k] * dy2 - p1[k] * dy1;
            }
            let q1 = (half * s - 1.0) * e + 1.0;
            let q2 = half * (e - 1.0);
            row_p[learned] = q2 * y2 - q1 * y1;
            row_v[learned] = q2 * dy2 - q1 * dy1;
        }
        Self {
            inv_delta: 1.0 / delta,
            points,
            cols,
            pos,
            vel,
        }
    }

    /// 1 / max over the grid of each position column (the auto-scale factors).
    pub fn auto_scale(&self) -> Vec<f64> {
        (0..self.cols)
            .map(|c| {
                let m = (0..self.points)
                    .map(|j| self.pos[j * self.cols + c])
                    .fold(f64::NEG_INFINITY, f64::max);
                1.0 / m
            })
            .collect()
    }

    /// Linear interpolation of both tables at scaled time `s ≥ 0` (held beyond the grid).
    #[inline(always)]
    pub fn interp(&self, s: f64, pos: &mut [f64], vel: &mut [f64]) {
        let c = self.cols;
        let u = s * self.inv_delta;
        let last = self.points - 1;
        if u >= last as f64 {
            pos[..c].copy_from_slice(&self.pos[last * c..(last + 1) * c]);
            vel[..c].copy_from_slice(&self.vel[last * c..(last + 1) * c]);
            return;
        }
        let i = u as usize;
        let f = u - i as f64;
        let (p0, p1) = self.pos[i * c..(i + 2) * c].split_at(c);
        let (v0, v1) = self.vel[i * c..(i + 2) * c].split_at(c);
        for k in 0..c {
            pos[k] = p0[k] + f * (p1[k] - p0[k]);
            vel[k] = v0[k] + f * (v1[k] - v0[k]);
        }
    }
}

/// A built ProDMP (internal; reached through [`crate::MovementPrimitive`]).
#[derive(Clone, Debug)]
pub(crate) struct ProDmp {
    pub tables: Tables,
    pub learned: usize,
    pub alpha: f64,
    /// Scale of each table column: s_w · a_k for the weights, s_g · a_g for the goal
    /// (a = auto-scale factors, 1 without auto scaling).
    pub col_scale: Vec<f64>,
    pub relative_goal: bool,
    pub disable_goal: bool,
    pub cache: Option<RowCache>,
}

/// Everything about one evaluation that does not depend on the output time.
#[derive(Clone, Debug)]
pub(crate) struct ProDmpCtx {
    pub tau: f64,
    pub delay: f64,
    /// Scaled time of the initial condition.
    pub s0: f64,
    /// Basis values B_j(s₀) and derivatives B_j′(s₀) at the initial time.
    pub b0: [f64; MAX_COLS],
    pub db0: [f64; MAX_COLS],
}

impl LinearRows for ProDmp {
    type Ctx = ProDmpCtx;

    #[inline(always)]
    fn ncols(&self) -> usize {
        self.learned + 3
    }

    #[inline(always)]
    fn context(&self, tau: f64, delay: f64, init_time: f64) -> ProDmpCtx {
        let s0 = phase::scaled_time(init_time, tau, delay);
        let mut ctx = ProDmpCtx {
            tau,
            delay,
            s0,
            b0: [0.0; MAX_COLS],
            db0: [0.0; MAX_COLS],
        };
        self.tables.interp(s0, &mut ctx.b0, &mut ctx.db0);
        ctx
    }

    #[inline(always)]
    fn rows(&self, ctx: &ProDmpCtx, t: f64, pos: &mut [f64], vel: &mut [f64]) {
        let s = phase::scaled_time(t, ctx.tau, ctx.delay);
        let nb = self.tables.cols;
        self.tables.interp(s, pos, vel);
        // The 2×2 initial-value system solved in closed form: with u = s − s₀ and
        // e = exp(−αu/2), ξ₁ = e(1 + αu/2), ξ₂ = e u, ξ₁′ = −(α²/4) u e, ξ₂′ = e(1 − αu/2).
        // (Dividing by det = y₁(s₀)² explicitly would underflow for late starts.)
        let half = 0.5 * self.alpha;
        let u = s - ctx.s0;
        let e = (-half * u).exp();
        let xi1 = e * (1.0 + half * u);
        let xi2 = e * u;
        let dxi1 = -half * half * u * e;
        let dxi2 = e * (1.0 - half * u);
        let inv_tau = 1.0 / ctx.tau;
        for j in 0..nb {
            pos[j] -= xi1 * ctx.b0[j] + xi2 * ctx.db0[j];
            vel[j] = (vel[j] - dxi1 * ctx.b0[j] - dxi2 * ctx.db0[j]) * inv_tau;
        }
        pos[nb] = xi1;
        pos[nb + 1] = xi2;
        vel[nb] = dxi1 * inv_tau;
        vel[nb + 1] = dxi2 * inv_tau;
    }

    #[inline(always)]
    fn coeffs(&self, ctx: &ProDmpCtx, weights: &[f64], y0: f64, v0: f64, out: &mut [f64]) {
        let k = self.learned;
        for ((o, &w), &sc) in out[..k].iter_mut().zip(weights).zip(&self.col_scale) {
            *o = sc * w;
        }
        let mut g = if self.disable_goal {
            0.0
        } else {
            self.col_scale[k] * weights[k]
        };
        if self.relative_goal {
            g += y0;
        }
        out[k] = g;
        out[k + 1] = y0;
        out[k + 2] = ctx.tau * v0;
    }

    #[inline(always)]
    fn pos_offset(&self, _y0: f64) -> f64 {
        0.0
    }

    fn cache(&self) -> Option<&RowCache> {
        self.cache.as_ref()
    }

    fn cache_valid(&self, init_time: f64, delay: f64) -> bool {
        // The cache is built for s₀ = 0, which holds whenever the start is not after the delay.
        init_time <= delay
    }

    fn weight_columns(&self, k: usize) -> (usize, f64) {
        (k, self.col_scale[k])
    }
}
