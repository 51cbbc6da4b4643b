//! The hot loops, written once and compiled twice: with fused multiply-add under
//! AVX2 + FMA (selected at run time through `pulp`, which keeps the dispatch safe) and with
//! plain multiply-add for any other x86-64 or non-x86 CPU.
//!
//! Degrees of freedom are processed in groups of [`LANES`]: for one time step the output
//! of up to eight joints is an 8-wide accumulator, updated with one broadcast basis value
//! per column. Eight f64 are two AVX2 registers, and the coefficients of a group (columns ×
//! 8) stay in registers across the time loop for the usual 5–8 columns.

/// Degrees of freedom handled together in one accumulator.
pub(crate) const LANES: usize = 8;

/// One accumulator: a value per DoF of a group.
pub(crate) type Lanes = [f64; LANES];

/// A computation generic over whether `f64::mul_add` may be used (it is a single
/// instruction only when FMA is enabled; otherwise it would be a slow library call).
pub(crate) trait Kernel {
    /// What the computation returns.
    type Output;
    /// Runs the computation; `FMA` says whether fused multiply-add is available.
    fn run<const FMA: bool>(self) -> Self::Output;
}

struct WithFma<K>(K);

impl<K: Kernel> pulp::NullaryFnOnce for WithFma<K> {
    type Output = K::Output;

    #[inline(always)]
    fn call(self) -> Self::Output {
        self.0.run::<true>()
    }
}

/// Runs `k` with AVX2 + FMA code generation when the CPU has it, portable code otherwise.
#[inline]
pub(crate) fn dispatch<K: Kernel>(k: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        return simd.vectorize(WithFma(k));
    }
    k.run::<false>()
}

/// a · b + c, fused when `FMA`.
#[inline(always)]
pub(crate) fn fmadd<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// Writes the first `lanes` values of `acc` to `out[..lanes]`.
#[inline(always)]
pub(crate) fn store(out: &mut [f64], acc: &Lanes, lanes: usize) {
    if lanes == LANES {
        out[..LANES].copy_from_slice(acc);
    } else {
        for (o, a) in out[..lanes].iter_mut().zip(acc) {
            *o = *a;
        }
    }
}

/// Evaluates `nt` time steps of a generator that is linear in its per-DoF coefficients:
///
/// pos[t][d] = off[d] + Σ_j rows_pos[t][j] · coeff[j][d],
/// vel[t][d] = Σ_j rows_vel[t][j] · coeff[j][d],
///
/// for the DoF group starting at `lane0` with `lanes` members. Rows are `ncols` wide and
/// row-major; outputs are time-major with row length `stride` (the number of DoF) and start
/// at time index `t0`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn linear_rows<const FMA: bool>(
    rows_pos: &[f64],
    rows_vel: &[f64],
    ncols: usize,
    nt: usize,
    coeff: &[Lanes],
    off: &Lanes,
    lanes: usize,
    pos_out: &mut [f64],
    vel_out: &mut [f64],
    stride: usize,
    lane0: usize,
    t0: usize,
) {
    let coeff = &coeff[..ncols];
    for t in 0..nt {
        let rp = &rows_pos[t * ncols..(t + 1) * ncols];
        let rv = &rows_vel[t * ncols..(t + 1) * ncols];
        let mut ap = *off;
        let mut av = [0.0; LANES];
        for ((&p, &v), c) in rp.iter().zip(rv).zip(coeff) {
            for l in 0..LANES {
                ap[l] = fmadd::<FMA>(p, c[l], ap[l]);
                av[l] = fmadd::<FMA>(v, c[l], av[l]);
            }
        }
        let base = (t0 + t) * stride + lane0;
        store(&mut pos_out[base..], &ap, lanes);
        store(&mut vel_out[base..], &av, lanes);
    }
}

/// State of one DoF group of a DMP during semi-implicit Euler integration, in scaled time:
/// position y, scaled velocity v = τ ẏ, goal g.
pub(crate) struct DmpState {
    pub y: Lanes,
    pub v: Lanes,
    pub g: Lanes,
}

/// Integrates `nt` steps of the DMP ÿ = α(β(g − y) − v) + f with f = Σ_k rows[i][k] w[k]
/// the forcing at the previous time and `ds[i]` the scaled-time increment of step i:
/// v += Δs · acc, y += Δs · v (semi-implicit Euler), reporting y and v/τ.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn dmp_steps<const FMA: bool>(
    state: &mut DmpState,
    rows: &[f64],
    ds: &[f64],
    ncols: usize,
    nt: usize,
    weights: &[Lanes],
    alpha: f64,
    beta: f64,
    inv_tau: f64,
    lanes: usize,
    pos_out: &mut [f64],
    vel_out: &mut [f64],
    stride: usize,
    lane0: usize,
    t0: usize,
) {
    let weights = &weights[..ncols];
    let DmpState { y, v, g } = state;
    for i in 0..nt {
        let row = &rows[i * ncols..(i + 1) * ncols];
        let mut f = [0.0; LANES];
        for (&r, w) in row.iter().zip(weights) {
            for l in 0..LANES {
                f[l] = fmadd::<FMA>(r, w[l], f[l]);
            }
        }
        let h = ds[i];
        let mut vel = [0.0; LANES];
        for l in 0..LANES {
            let acc = alpha * (beta * (g[l] - y[l]) - v[l]) + f[l];
            v[l] = fmadd::<FMA>(h, acc, v[l]);
            y[l] = fmadd::<FMA>(h, v[l], y[l]);
            vel[l] = v[l] * inv_tau;
        }
        let base = (t0 + i) * stride + lane0;
        store(&mut pos_out[base..], y, lanes);
        store(&mut vel_out[base..], &vel, lanes);
    }
}
