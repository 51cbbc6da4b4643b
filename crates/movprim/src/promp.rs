//! ProMP: y(t) = y₀ + s Σ_k φ_k(z(t)) w_k per DoF, with the linear phase z and the
//! normalised RBF basis; y₀ (the initial position) is added when zero-start padding is
//! used. Padded basis functions take part in the normalisation, their weights are 0.
//!
//! Velocities are the analytic time derivative
//! ẏ(t) = s Σ_k dφ_k/dz · dz/dt · w_k. The reference implementation (MP_PyTorch) uses a
//! forward difference of the positions instead, (y(t_{i+1}) − y(t_i))/Δt with the last
//! value repeated; the two agree to O(Δt) (see `tests/promp.rs`). The analytic form is
//! exact at every time point, also for irregular grids, and costs the same.

use crate::basis::NormalizedRbf;
use crate::phase;
use crate::shared::{LinearRows, MAX_BASIS, RowCache};

/// A built ProMP (internal; reached through [`crate::MovementPrimitive`]).
#[derive(Clone, Debug)]
pub(crate) struct ProMp {
    pub basis: NormalizedRbf,
    /// Index of the first learned basis (number of zero-start basis functions).
    pub first: usize,
    /// Number of learned basis functions.
    pub learned: usize,
    pub weight_scale: f64,
    /// Whether y₀ is added (zero-start padding in use).
    pub add_init_pos: bool,
    /// Rows on the default grid when τ and delay are fixed.
    pub cache: Option<RowCache>,
}

/// Phase parameters of one evaluation.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ProMpCtx {
    pub tau: f64,
    pub delay: f64,
}

impl LinearRows for ProMp {
    type Ctx = ProMpCtx;

    #[inline(always)]
    fn ncols(&self) -> usize {
        self.learned
    }

    #[inline(always)]
    fn context(&self, tau: f64, delay: f64, _init_time: f64) -> ProMpCtx {
        ProMpCtx { tau, delay }
    }

    #[inline(always)]
    fn rows(&self, ctx: &ProMpCtx, t: f64, pos: &mut [f64], vel: &mut [f64]) {
        let (z, dz) = phase::linear(t, ctx.tau, ctx.delay);
        let mut v = [0.0; MAX_BASIS];
        let mut d = [0.0; MAX_BASIS];
        self.basis.eval_with_derivative(z, &mut v, &mut d);
        let range = self.first..self.first + self.learned;
        for ((p, q), (&bv, &bd)) in pos[..self.learned]
            .iter_mut()
            .zip(vel[..self.learned].iter_mut())
            .zip(v[range.clone()].iter().zip(&d[range]))
        {
            *p = bv;
            *q = bd * dz;
        }
    }

    #[inline(always)]
    fn coeffs(&self, _ctx: &ProMpCtx, weights: &[f64], _y0: f64, _v0: f64, out: &mut [f64]) {
        for (o, &w) in out[..self.learned].iter_mut().zip(weights) {
            *o = self.weight_scale * w;
        }
    }

    #[inline(always)]
    fn pos_offset(&self, y0: f64) -> f64 {
        if self.add_init_pos { y0 } else { 0.0 }
    }

    fn cache(&self) -> Option<&RowCache> {
        self.cache.as_ref()
    }

    fn cache_valid(&self, _init_time: f64, _delay: f64) -> bool {
        true
    }

    fn weight_columns(&self, k: usize) -> (usize, f64) {
        (k, self.weight_scale)
    }
}
