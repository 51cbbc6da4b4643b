//! Low-level items shared by the generators, the builders and the batch engine: size
//! limits, the row interface of the linear generators, the default-grid row cache and the
//! parameter layout. A leaf module: it uses nothing else of the crate.

/// Largest total number of basis functions (learned plus padding) per DoF.
pub const MAX_BASIS: usize = 64;
/// Largest number of per-DoF columns of a linear generator (ProDMP: weights, goal, y₀, τẏ₀).
pub(crate) const MAX_COLS: usize = MAX_BASIS + 3;
/// Time steps whose basis rows are computed together when they are not cached.
pub(crate) const CHUNK: usize = 16;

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

/// Rows of a linear generator at `times` for phase (`tau`, `delay`) and a start at
/// `init_time`: (pos rows, vel rows), `[T, ncols]` each.
pub(crate) fn rows_at<E: LinearRows>(
    e: &E,
    times: &[f64],
    tau: f64,
    delay: f64,
    init_time: f64,
) -> (Vec<f64>, Vec<f64>) {
    let nc = e.ncols();
    let ctx = e.context(tau, delay, init_time);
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
    (pos, vel)
}

/// The rows of the default grid for a start at time 0.
pub(crate) fn build_row_cache<E: LinearRows>(
    e: &E,
    grid: &[f64],
    tau: f64,
    delay: f64,
) -> RowCache {
    let (pos, vel) = rows_at(e, grid, tau, delay, 0.0);
    RowCache { pos, vel }
}

/// The parameter layout and timing of a built primitive: which phase parameters lead the
/// parameter vector, their bounds, the fixed τ and delay, and the default time grid.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    pub num_dof: usize,
    pub learn_tau: bool,
    pub learn_delay: bool,
    pub num_phase_params: usize,
    pub weights_per_dof: usize,
    pub tau: f64,
    pub delay: f64,
    pub tau_bounds: (f64, f64),
    pub delay_bounds: (f64, f64),
    pub duration: f64,
    pub dt: f64,
    pub grid: Vec<f64>,
}

impl Layout {
    /// Length of a parameter vector.
    pub fn num_params(&self) -> usize {
        self.num_phase_params + self.num_dof * self.weights_per_dof
    }

    /// τ and delay the trajectory of `params` actually uses (clipped to the bounds).
    pub fn phase_of(&self, params: &[f64]) -> (f64, f64) {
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

    /// Whether neither τ nor the delay is learned.
    pub fn phase_fixed(&self) -> bool {
        !self.learn_tau && !self.learn_delay
    }
}
