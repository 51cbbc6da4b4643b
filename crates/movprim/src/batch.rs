//! The batch engine: evaluates a batch of trajectories for a built generator, without
//! allocation, with the lanes of [`crate::kernel`] (DoF groups of `LANES`, AVX2 + FMA
//! selected at run time). Linear generators (ProMP, ProDMP) use the cached default-grid
//! rows when τ and the delay are fixed and the times are the default grid, and otherwise
//! compute rows in chunks of `CHUNK` time steps; the DMP integrates `DMP_INTERLEAVE`
//! trajectories together when they share τ and the delay.

use crate::builders::Engine;
use crate::check::{check_finite, check_len};
use crate::dmp::{Dmp, DmpCache};
use crate::error::MpError;
use crate::kernel::{self, DmpState, Kernel, LANES, Lanes};
use crate::shared::{CHUNK, Layout, LinearRows, MAX_BASIS, MAX_COLS, RowCache};
use std::ops::Range;

/// The inputs and outputs of one batch evaluation.
pub(crate) struct BatchArgs<'a> {
    pub params: &'a [f64],
    pub init_time: f64,
    pub init_pos: &'a [f64],
    pub init_vel: &'a [f64],
    pub times: &'a [f64],
    pub pos_out: &'a mut [f64],
    pub vel_out: &'a mut [f64],
    pub batch: usize,
}

/// Validates the inputs of a batch and returns its size; the outputs are not touched.
#[allow(clippy::too_many_arguments)]
pub(crate) fn validate(
    lay: &Layout,
    engine: &Engine,
    params: &[f64],
    init_time: f64,
    init_pos: &[f64],
    init_vel: &[f64],
    times: &[f64],
    pos_out: &[f64],
    vel_out: &[f64],
) -> Result<usize, MpError> {
    let np = lay.num_params();
    if !params.len().is_multiple_of(np) {
        return Err(MpError::NotWholeRows {
            name: "params",
            row: np,
            actual: params.len(),
        });
    }
    let batch = params.len() / np;
    let d = lay.num_dof;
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
    if let Engine::Dmp(_) = *engine {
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
    if !matches!(*engine, Engine::ProMp(_)) {
        for b in 0..batch {
            let (_, delay) = lay.phase_of(&params[b * np..(b + 1) * np]);
            if init_time < delay && init_vel[b * d..(b + 1) * d].iter().any(|&v| v != 0.0) {
                return Err(MpError::VelocityBeforeDelay { init_time, delay });
            }
        }
    }
    Ok(batch)
}

/// Evaluates the batch `a` (validated by [`validate`]) with `engine`.
pub(crate) fn run(lay: &Layout, engine: &Engine, a: BatchArgs<'_>) {
    match engine {
        Engine::ProMp(e) => kernel::dispatch(LinearBatch { lay, e, a }),
        Engine::ProDmp(e) => kernel::dispatch(LinearBatch { lay, e, a }),
        Engine::Dmp(e) => kernel::dispatch(DmpBatch { lay, e, a }),
    }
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
    lay: &'a Layout,
    e: &'a E,
    a: BatchArgs<'a>,
}

/// Where a span of episodes takes its basis rows from.
enum RowSource<'r> {
    /// The cached rows of the default grid: every time step at once.
    Cached(&'r RowCache),
    /// Rows computed into these position and velocity buffers, `CHUNK` time steps at a
    /// time.
    Computed(&'r mut [f64], &'r mut [f64]),
}

impl<E: LinearRows> Kernel for LinearBatch<'_, E> {
    type Output = ();

    /// Every episode shares one phase when τ and the delay are fixed (rows from the cache
    /// on the default grid, else computed once for the whole batch); otherwise each
    /// episode is a span of its own with its own phase.
    #[inline(always)]
    fn run<const FMA: bool>(self) {
        let LinearBatch { lay, e, mut a } = self;
        let np = lay.num_params();
        let mut coeff = [[0.0; LANES]; MAX_COLS];
        let fixed = lay.phase_fixed();

        if fixed
            && e.cache_valid(a.init_time, lay.delay)
            && a.times == lay.grid.as_slice()
            && let Some(cache) = e.cache()
        {
            let ctx = e.context(lay.tau, lay.delay, a.init_time);
            let all = 0..a.batch;
            linear_span::<FMA, E>(
                lay,
                e,
                &mut a,
                &ctx,
                all,
                RowSource::Cached(cache),
                &mut coeff,
            );
            return;
        }

        let mut rp = [0.0; CHUNK * MAX_COLS];
        let mut rv = [0.0; CHUNK * MAX_COLS];
        if fixed {
            let ctx = e.context(lay.tau, lay.delay, a.init_time);
            let all = 0..a.batch;
            let rows = RowSource::Computed(&mut rp, &mut rv);
            linear_span::<FMA, E>(lay, e, &mut a, &ctx, all, rows, &mut coeff);
        } else {
            for b in 0..a.batch {
                let (tau, delay) = lay.phase_of(&a.params[b * np..(b + 1) * np]);
                let ctx = e.context(tau, delay, a.init_time);
                let rows = RowSource::Computed(&mut rp, &mut rv);
                linear_span::<FMA, E>(lay, e, &mut a, &ctx, b..b + 1, rows, &mut coeff);
            }
        }
    }
}

/// Evaluates the episodes `episodes` of `a`, which share the evaluation context `ctx`,
/// with the basis rows of `rows`: per block of time steps (the whole grid from the cache,
/// else `CHUNK` steps computed once for the span), every episode and DoF group of the span.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn linear_span<const FMA: bool, E: LinearRows>(
    lay: &Layout,
    e: &E,
    a: &mut BatchArgs<'_>,
    ctx: &E::Ctx,
    episodes: Range<usize>,
    mut rows: RowSource<'_>,
    coeff: &mut [Lanes; MAX_COLS],
) {
    let d = lay.num_dof;
    let np = lay.num_params();
    let nph = lay.num_phase_params;
    let wpd = lay.weights_per_dof;
    let nt = a.times.len();
    let nc = e.ncols();
    let groups = d.div_ceil(LANES);
    let per = nt * d;
    let mut t0 = 0;
    while t0 < nt {
        let (pos_rows, vel_rows, n): (&[f64], &[f64], usize) = match &mut rows {
            RowSource::Cached(cache) => (&cache.pos, &cache.vel, nt),
            RowSource::Computed(rp, rv) => {
                let n = CHUNK.min(nt - t0);
                for i in 0..n {
                    e.rows(
                        ctx,
                        a.times[t0 + i],
                        &mut rp[i * nc..(i + 1) * nc],
                        &mut rv[i * nc..(i + 1) * nc],
                    );
                }
                (&rp[..], &rv[..], n)
            }
        };
        for b in episodes.clone() {
            let w = &a.params[b * np + nph..(b + 1) * np];
            let y0 = &a.init_pos[b * d..(b + 1) * d];
            let v0 = &a.init_vel[b * d..(b + 1) * d];
            let po = &mut a.pos_out[b * per..(b + 1) * per];
            let vo = &mut a.vel_out[b * per..(b + 1) * per];
            for g in 0..groups {
                let (off, lanes) = fill_coeffs(e, ctx, w, wpd, y0, v0, g, coeff);
                kernel::linear_rows::<FMA>(
                    pos_rows,
                    vel_rows,
                    nc,
                    n,
                    &coeff[..],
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
        t0 += n;
    }
}

struct DmpBatch<'a> {
    lay: &'a Layout,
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
        let DmpBatch { lay, e, a } = self;
        let d = lay.num_dof;
        let np = lay.num_params();
        let nph = lay.num_phase_params;
        let wpd = lay.weights_per_dof;
        let k = e.learned;
        let nt = a.times.len();
        let per = nt * d;
        let (tau, delay) = lay.phase_of(&a.params[b0 * np..(b0 + 1) * np]);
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
        let fixed = self.lay.phase_fixed();
        let cache = if fixed
            && self.a.init_time <= self.lay.delay
            && self.a.times == self.lay.grid.as_slice()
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
