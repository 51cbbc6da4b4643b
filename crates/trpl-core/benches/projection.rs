//! Throughput of the batch projections: batches of 64, 1024 and 16384 states, dimensions
//! 7, 15 and 35, diagonal and full covariances, forward and forward+backward, on one
//! thread and on all cores (a rayon pool of each size).
//!
//! ```text
//! cargo bench -p trpl-core --bench projection -- --warm-up-time 1 --measurement-time 3
//! ```
//!
//! Inputs are random with both constraints active in every state (the expensive case).
//! Criterion reports throughput in states per second (`Throughput::Elements(n)`).
//!
//! `diag_kl` and `diag_kinds` measure the steady state of a training loop: one
//! `DiagProjection` re-projects every batch into its buffers (`reproject`, `backward_*_into`),
//! so nothing is allocated. `diag_alloc` is the same work with a fresh `DiagProjection`
//! (and fresh gradient vectors) per call, as the burn operation does. The full-covariance
//! groups use fresh values (their cost is arithmetic).
// criterion_group! generates undocumented items.
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use trpl_core::full::CovGrad;
use trpl_core::{DiagProjection, FullProjection, ProjectionConfig, ProjectionKind};

const BATCHES: [usize; 3] = [64, 1024, 16384];
const DIMS: [usize; 3] = [7, 15, 35];

struct DiagInput {
    mean: Vec<f64>,
    std: Vec<f64>,
    old_mean: Vec<f64>,
    old_std: Vec<f64>,
    g: Vec<f64>,
}

fn diag_input(n: usize, d: usize) -> DiagInput {
    let mut r = ChaCha8Rng::seed_from_u64(7);
    let mut u = |lo: f64, hi: f64| r.random_range(lo..hi);
    let old_mean: Vec<f64> = (0..n * d).map(|_| u(-1.0, 1.0)).collect();
    let old_std: Vec<f64> = (0..n * d).map(|_| u(0.5, 1.5)).collect();
    let mean = old_mean.iter().map(|m| m + u(-0.3, 0.3)).collect();
    let std = old_std.iter().map(|s| s * u(-0.5, 0.5).exp()).collect();
    let g = (0..n * d).map(|_| u(-1.0, 1.0)).collect();
    DiagInput {
        mean,
        std,
        old_mean,
        old_std,
        g,
    }
}

struct FullInput {
    mean: Vec<f64>,
    chol: Vec<f64>,
    old_mean: Vec<f64>,
    old_chol: Vec<f64>,
    g_mean: Vec<f64>,
    g_chol: Vec<f64>,
}

fn full_input(n: usize, d: usize) -> FullInput {
    let mut r = ChaCha8Rng::seed_from_u64(8);
    let mut u = |lo: f64, hi: f64| r.random_range(lo..hi);
    let off = 0.4 / (d as f64).sqrt();
    let mut old_chol = vec![0.0; n * d * d];
    let mut chol = vec![0.0; n * d * d];
    let mut g_chol = vec![0.0; n * d * d];
    for s in 0..n {
        for i in 0..d {
            for j in 0..i {
                let k = s * d * d + i * d + j;
                old_chol[k] = u(-off, off);
                chol[k] = old_chol[k] + u(-0.3 * off, 0.3 * off);
                g_chol[k] = u(-1.0, 1.0);
            }
            let k = s * d * d + i * d + i;
            old_chol[k] = u(0.5, 1.5);
            chol[k] = old_chol[k] * u(-0.3, 0.3).exp();
            g_chol[k] = u(-1.0, 1.0);
        }
    }
    let old_mean: Vec<f64> = (0..n * d).map(|_| u(-1.0, 1.0)).collect();
    let mean = old_mean.iter().map(|m| m + u(-0.3, 0.3)).collect();
    let g_mean = (0..n * d).map(|_| u(-1.0, 1.0)).collect();
    FullInput {
        mean,
        chol,
        old_mean,
        old_chol,
        g_mean,
        g_chol,
    }
}

/// Runs `f` `iters` times inside `pool` and returns the wall-clock time. The hop into the
/// pool happens once per criterion sample, not once per iteration, so a sleeping worker's
/// wake-up latency does not pollute small batches.
fn timed<F: FnMut() + Send>(pool: &rayon::ThreadPool, iters: u64, mut f: F) -> std::time::Duration {
    pool.install(|| {
        let start = std::time::Instant::now();
        for _ in 0..iters {
            f();
        }
        start.elapsed()
    })
}

fn pools() -> Vec<(String, rayon::ThreadPool)> {
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut out = vec![(
        "1thread".to_string(),
        rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool"),
    )];
    if all > 1 {
        out.push((
            format!("{all}threads"),
            rayon::ThreadPoolBuilder::new()
                .num_threads(all)
                .build()
                .expect("pool"),
        ));
    }
    out
}

fn bench_diag(c: &mut Criterion) {
    let cfg = ProjectionConfig::new(ProjectionKind::Kl, 0.005, 0.0005);
    let pools = pools();
    for d in DIMS {
        let mut group = c.benchmark_group(format!("diag_kl/d{d}"));
        for n in BATCHES {
            group.throughput(Throughput::Elements(n as u64));
            for (name, pool) in &pools {
                // Inputs are built inside the closures, which criterion only calls for the
                // benchmarks a filter selects.
                group.bench_function(BenchmarkId::new(format!("fwd/{name}"), n), |b| {
                    let x = diag_input(n, d);
                    let mut p =
                        DiagProjection::new(&cfg, d, &x.mean, &x.std, &x.old_mean, &x.old_std)
                            .expect("valid");
                    assert_eq!(p.stats().cov_active, n, "every state active");
                    b.iter_custom(|iters| {
                        timed(pool, iters, || {
                            p.reproject(&cfg, d, &x.mean, &x.std, &x.old_mean, &x.old_std)
                                .expect("valid");
                            black_box(p.proj_std());
                        })
                    })
                });
                group.bench_function(BenchmarkId::new(format!("fwd_bwd/{name}"), n), |b| {
                    let x = diag_input(n, d);
                    let mut p =
                        DiagProjection::new(&cfg, d, &x.mean, &x.std, &x.old_mean, &x.old_std)
                            .expect("valid");
                    let (mut gm, mut gs) = (Vec::new(), Vec::new());
                    b.iter_custom(|iters| {
                        timed(pool, iters, || {
                            p.reproject(&cfg, d, &x.mean, &x.std, &x.old_mean, &x.old_std)
                                .expect("valid");
                            p.backward_mean_into(&x.g, &mut gm).expect("shape");
                            p.backward_std_into(&x.g, &mut gs).expect("shape");
                            black_box((&gm, &gs));
                        })
                    })
                });
            }
        }
        group.finish();
    }
    // The same work with fresh allocations per call (what the burn operation does).
    let d = 15;
    let pool = &pools[0].1;
    let mut group = c.benchmark_group(format!("diag_alloc/d{d}"));
    for n in BATCHES {
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(BenchmarkId::new("fwd_bwd/1thread", n), |b| {
            let x = diag_input(n, d);
            b.iter_custom(|iters| {
                timed(pool, iters, || {
                    let p = DiagProjection::new(&cfg, d, &x.mean, &x.std, &x.old_mean, &x.old_std)
                        .expect("valid");
                    black_box((
                        p.backward_mean(&x.g).expect("shape"),
                        p.backward_std(&x.g).expect("shape"),
                    ));
                })
            })
        });
    }
    group.finish();
}

fn bench_diag_kinds(c: &mut Criterion) {
    // The closed-form kinds at the headline size, single thread.
    let (n, d) = (1024, 15);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let mut group = c.benchmark_group("diag_kinds/d15/n1024");
    group.throughput(Throughput::Elements(n as u64));
    for kind in ProjectionKind::ALL {
        let cfg = ProjectionConfig::new(kind, 0.005, 0.0005);
        group.bench_function(format!("fwd_bwd/1thread/{}", kind.name()), |b| {
            let x = diag_input(n, d);
            b.iter(|| {
                pool.install(|| {
                    let p = DiagProjection::new(&cfg, d, &x.mean, &x.std, &x.old_mean, &x.old_std)
                        .expect("valid");
                    (
                        p.backward_mean(&x.g).expect("shape"),
                        p.backward_std(&x.g).expect("shape"),
                    )
                })
            })
        });
    }
    group.finish();
}

fn bench_full(c: &mut Criterion) {
    let pools = pools();
    for kind in [
        ProjectionKind::Kl,
        ProjectionKind::W2,
        ProjectionKind::Frobenius,
    ] {
        let cfg = ProjectionConfig::new(kind, 0.005, 0.0005);
        for d in DIMS {
            let mut group = c.benchmark_group(format!("full_{}/d{d}", kind.name()));
            // A full d = 35 projection costs hundreds of microseconds per state: keep the
            // sample count at criterion's minimum so the largest batches finish.
            group.sample_size(10);
            for n in BATCHES {
                if kind != ProjectionKind::Kl && n != 1024 {
                    continue;
                }
                let input = || {
                    let x = full_input(n, d);
                    let check =
                        FullProjection::new(&cfg, d, &x.mean, &x.chol, &x.old_mean, &x.old_chol)
                            .expect("valid");
                    assert_eq!(check.stats().cov_active, n, "every state active");
                    x
                };
                group.throughput(Throughput::Elements(n as u64));
                for (name, pool) in &pools {
                    group.bench_function(BenchmarkId::new(format!("fwd/{name}"), n), |b| {
                        let x = input();
                        b.iter(|| {
                            pool.install(|| {
                                FullProjection::new(
                                    &cfg,
                                    d,
                                    &x.mean,
                                    &x.chol,
                                    &x.old_mean,
                                    &x.old_chol,
                                )
                                .expect("valid")
                            })
                        })
                    });
                    group.bench_function(BenchmarkId::new(format!("fwd_bwd/{name}"), n), |b| {
                        let x = input();
                        b.iter(|| {
                            pool.install(|| {
                                let p = FullProjection::new(
                                    &cfg,
                                    d,
                                    &x.mean,
                                    &x.chol,
                                    &x.old_mean,
                                    &x.old_chol,
                                )
                                .expect("valid");
                                (
                                    p.backward_mean(&x.g_mean).expect("shape"),
                                    p.backward_cov(CovGrad::Chol(&x.g_chol)).expect("shape"),
                                )
                            })
                        })
                    });
                }
            }
            group.finish();
        }
    }
}

criterion_group!(benches, bench_diag, bench_diag_kinds, bench_full);
criterion_main!(benches);
