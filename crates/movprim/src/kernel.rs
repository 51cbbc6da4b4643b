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
///
/// With `spill`, a short group may write all eight values when `out` has room: the extra
/// values land on the start of the next time row, which is written afterwards (the caller
/// guarantees that order: a single DoF group, time ascending). Otherwise every length is a
/// separate constant-size copy, which compiles to register moves; a variable-length copy
/// would become a `memmove` call per row and keep the accumulators out of registers.
#[inline(always)]
pub(crate) fn store(out: &mut [f64], acc: &Lanes, lanes: usize, spill: bool) {
    if lanes == LANES || (spill && out.len() >= LANES) {
        out[..LANES].copy_from_slice(acc);
        return;
    }
    macro_rules! copy {
        ($($n:literal)*) => {
            match lanes {
                $($n => out[..$n].copy_from_slice(&acc[..$n]),)*
                _ => {}
            }
        };
    }
    copy!(1 2 3 4 5 6 7);
}

/// Evaluates `nt` time steps of a generator that is linear in its per-DoF coefficients:
///
/// pos[t][d] = off[d] + Σ_j rows_pos[t][j] · coeff[j][d],
/// vel[t][d] = Σ_j rows_vel[t][j] · coeff[j][d],
///
/// for the DoF group starting at `lane0` with `lanes` members. Rows are `ncols` wide and
/// row-major; outputs are time-major with row length `stride` (the number of DoF) and start
/// at time index `t0`. Common column counts get a fully unrolled version whose
/// coefficients and accumulators stay in registers.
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
    macro_rules! fixed {
        ($($n:literal)*) => {
            match ncols {
                $($n => linear_rows_fixed::<FMA, $n>(
                    rows_pos, rows_vel, nt, coeff, off, lanes, pos_out, vel_out, stride, lane0, t0,
                ),)*
                _ => linear_rows_any::<FMA>(
                    rows_pos, rows_vel, ncols, nt, coeff, off, lanes, pos_out, vel_out, stride,
                    lane0, t0,
                ),
            }
        };
    }
    fixed!(1 2 3 4 5 6 7 8 9 10);
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn linear_rows_fixed<const FMA: bool, const NC: usize>(
    rows_pos: &[f64],
    rows_vel: &[f64],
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
    let c: [Lanes; NC] = coeff[..NC].try_into().expect("NC columns");
    let spill = stride <= LANES;
    let rows_pos = &rows_pos[..nt * NC];
    let rows_vel = &rows_vel[..nt * NC];
    for (t, (rp, rv)) in rows_pos
        .chunks_exact(NC)
        .zip(rows_vel.chunks_exact(NC))
        .enumerate()
    {
        let mut ap = *off;
        let mut av = [0.0; LANES];
        for j in 0..NC {
            let (p, v) = (rp[j], rv[j]);
            for l in 0..LANES {
                ap[l] = fmadd::<FMA>(p, c[j][l], ap[l]);
                av[l] = fmadd::<FMA>(v, c[j][l], av[l]);
            }
        }
        let base = (t0 + t) * stride + lane0;
        store(&mut pos_out[base..], &ap, lanes, spill);
        store(&mut vel_out[base..], &av, lanes, spill);
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn linear_rows_any<const FMA: bool>(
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
    // One DoF group: rows are written in time order, so spilling into the next is safe.
    let spill = stride <= LANES;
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
        store(&mut pos_out[base..], &ap, lanes, spill);
        store(&mut vel_out[base..], &av, lanes, spill);
    }
}

/// State of one DoF group of a DMP during semi-implicit Euler integration, in scaled time:
/// position y, scaled velocity v = τ ẏ, goal g.
pub(crate) struct DmpState {
    pub y: Lanes,
    pub v: Lanes,
    pub g: Lanes,
}

/// Integrates `nt` steps of the DMP ÿ = α(β(g − y) − v) + f for `S` trajectories that share
/// their forcing rows (same τ, delay and times): f = Σ_k rows[i][k] w[k] is the forcing at
/// the previous time and `ds[i]` the scaled-time increment of step i; v += Δs · acc,
/// y += Δs · v (semi-implicit Euler), reporting y and v/τ.
///
/// Each step depends on the previous one, so a single trajectory is bound by the latency
/// of that chain; stepping several independent trajectories together hides it.
/// `weights` holds `ncols` coefficient groups per trajectory, trajectory-major; the outputs
/// are one `[T, stride]` slice per trajectory.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn dmp_steps<const FMA: bool, const S: usize>(
    states: &mut [DmpState; S],
    rows: &[f64],
    ds: &[f64],
    ncols: usize,
    nt: usize,
    weights: &[Lanes],
    alpha: f64,
    beta: f64,
    inv_tau: f64,
    lanes: usize,
    pos_out: &mut [&mut [f64]; S],
    vel_out: &mut [&mut [f64]; S],
    stride: usize,
    lane0: usize,
    t0: usize,
) {
    macro_rules! fixed {
        ($($n:literal)*) => {
            match ncols {
                $($n => dmp_steps_n::<FMA, S, $n>(
                    states, rows, ds, $n, nt, weights, alpha, beta, inv_tau, lanes, pos_out,
                    vel_out, stride, lane0, t0,
                ),)*
                _ => dmp_steps_n::<FMA, S, 0>(
                    states, rows, ds, ncols, nt, weights, alpha, beta, inv_tau, lanes, pos_out,
                    vel_out, stride, lane0, t0,
                ),
            }
        };
    }
    fixed!(1 2 3 4 5 6 7 8 9 10);
}

/// [`dmp_steps`] with the column count `NC` known at compile time (`NC = 0`: use `ncols`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn dmp_steps_n<const FMA: bool, const S: usize, const NC: usize>(
    states: &mut [DmpState; S],
    rows: &[f64],
    ds: &[f64],
    ncols: usize,
    nt: usize,
    weights: &[Lanes],
    alpha: f64,
    beta: f64,
    inv_tau: f64,
    lanes: usize,
    pos_out: &mut [&mut [f64]; S],
    vel_out: &mut [&mut [f64]; S],
    stride: usize,
    lane0: usize,
    t0: usize,
) {
    let nc = if NC == 0 { ncols } else { NC };
    let spill = stride <= LANES;
    let (mut y, mut v, g): ([Lanes; S], [Lanes; S], [Lanes; S]) = (
        std::array::from_fn(|s| states[s].y),
        std::array::from_fn(|s| states[s].v),
        std::array::from_fn(|s| states[s].g),
    );
    for i in 0..nt {
        let row = &rows[i * nc..(i + 1) * nc];
        let h = ds[i];
        let base = (t0 + i) * stride + lane0;
        for s in 0..S {
            let w = &weights[s * nc..(s + 1) * nc];
            let mut f = [0.0; LANES];
            for j in 0..nc {
                for l in 0..LANES {
                    f[l] = fmadd::<FMA>(row[j], w[j][l], f[l]);
                }
            }
            let mut vel = [0.0; LANES];
            for l in 0..LANES {
                let acc = alpha * (beta * (g[s][l] - y[s][l]) - v[s][l]) + f[l];
                v[s][l] = fmadd::<FMA>(h, acc, v[s][l]);
                y[s][l] = fmadd::<FMA>(h, v[s][l], y[s][l]);
                vel[l] = v[s][l] * inv_tau;
            }
            store(&mut pos_out[s][base..], &y[s], lanes, spill);
            store(&mut vel_out[s][base..], &vel, lanes, spill);
        }
    }
    for s in 0..S {
        states[s].y = y[s];
        states[s].v = v[s];
    }
}
