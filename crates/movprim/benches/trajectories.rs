//! Batched trajectory generation, the BBRL hot path: 160 parameter vectors per iteration.
//!
//! Run with `cargo bench -p movprim --bench trajectories -- --warm-up-time 1 --measurement-time 3`.

use std::hint::black_box;

use criterion::{Criterion, criterion_main};
use movprim::{DmpConfig, MovementPrimitive, MpCommon, MpConfig, ProDmpConfig, ProMpConfig};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const BATCH: usize = 160;
const DOF: usize = 7;

struct Inputs {
    params: Vec<f64>,
    init_pos: Vec<f64>,
    init_vel: Vec<f64>,
    times: Vec<f64>,
    pos: Vec<f64>,
    vel: Vec<f64>,
}

fn inputs(mp: &MovementPrimitive, zero_vel: bool) -> Inputs {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (lo, hi) = mp.param_bounds();
    let params = (0..BATCH * mp.num_params())
        .map(|i| {
            let j = i % mp.num_params();
            if lo[j].is_finite() {
                rng.random_range(lo[j]..=hi[j])
            } else {
                rng.random_range(-1.0..1.0)
            }
        })
        .collect();
    let init_pos = (0..BATCH * DOF)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let init_vel = (0..BATCH * DOF)
        .map(|_| {
            if zero_vel {
                0.0
            } else {
                rng.random_range(-0.1..0.1)
            }
        })
        .collect();
    let times = mp.default_times().to_vec();
    let n = BATCH * times.len() * DOF;
    Inputs {
        params,
        init_pos,
        init_vel,
        times,
        pos: vec![0.0; n],
        vel: vec![0.0; n],
    }
}

fn bench_batch(c: &mut Criterion, name: &str, mp: &MovementPrimitive, zero_vel: bool) {
    let mut x = inputs(mp, zero_vel);
    c.bench_function(name, |b| {
        b.iter(|| {
            mp.trajectories_into(
                black_box(&x.params),
                0.0,
                &x.init_pos,
                &x.init_vel,
                &x.times,
                &mut x.pos,
                &mut x.vel,
            )
            .expect("valid inputs")
        })
    });
}

/// 100 steps: 2 s at dt = 0.02 s.
fn promp(learn: bool) -> MovementPrimitive {
    MpConfig::Promp(ProMpConfig {
        common: MpCommon {
            num_dof: DOF,
            basis_bandwidth_factor: 2.0,
            learn_tau: learn,
            learn_delay: learn,
            ..MpCommon::promp()
        },
    })
    .build()
    .expect("valid config")
}

fn benches(c: &mut Criterion) {
    bench_batch(c, "promp_160x7dof_5+1basis_100steps", &promp(false), false);
    bench_batch(
        c,
        "promp_learned_tau_delay_160x7dof_100steps",
        &promp(true),
        false,
    );

    // One trajectory per call, as a per-episode rollout worker calls it.
    let mp = promp(false);
    let mut x = inputs(&mp, false);
    let (np, n) = (mp.num_params(), x.times.len() * DOF);
    c.bench_function("promp_single_7dof_5+1basis_100steps", |b| {
        b.iter(|| {
            mp.trajectory_into(
                black_box(&x.params[..np]),
                0.0,
                &x.init_pos[..DOF],
                &x.init_vel[..DOF],
                &x.times,
                &mut x.pos[..n],
                &mut x.vel[..n],
            )
            .expect("valid inputs")
        })
    });

    let prodmp = MpConfig::Prodmp(ProDmpConfig {
        common: MpCommon {
            num_dof: DOF,
            ..MpCommon::prodmp()
        },
        ..ProDmpConfig::default()
    })
    .build()
    .expect("valid config");
    bench_batch(c, "prodmp_160x7dof_5basis_100steps", &prodmp, false);

    let prodmp_learned = MpConfig::Prodmp(ProDmpConfig {
        common: MpCommon {
            num_dof: DOF,
            learn_tau: true,
            learn_delay: true,
            tau_bounds: Some((0.8, 1.5)),
            delay_bounds: Some((0.05, 0.15)),
            ..MpCommon::prodmp()
        },
        ..ProDmpConfig::default()
    })
    .build()
    .expect("valid config");
    bench_batch(
        c,
        "prodmp_learned_tau_delay_160x7dof_100steps",
        &prodmp_learned,
        true,
    );

    let dmp = MpConfig::Dmp(DmpConfig {
        common: MpCommon {
            num_dof: DOF,
            ..MpCommon::dmp()
        },
        ..DmpConfig::default()
    })
    .build()
    .expect("valid config");
    bench_batch(c, "dmp_160x7dof_5basis_100steps", &dmp, false);

    let mp = promp(false);
    let x = inputs(&mp, false);
    let nw = mp.num_params();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let l: Vec<f64> = (0..nw * nw)
        .map(|i| {
            if i / nw >= i % nw {
                rng.random_range(-0.1..0.1)
            } else {
                0.0
            }
        })
        .collect();
    let mut cov = vec![0.0; nw * nw];
    for i in 0..nw {
        for j in 0..nw {
            cov[i * nw + j] = (0..nw).map(|k| l[i * nw + k] * l[j * nw + k]).sum::<f64>()
                + if i == j { 1e-3 } else { 0.0 };
        }
    }
    c.bench_function("promp_trajectory_covariance_7dof_5basis_100steps", |b| {
        b.iter(|| {
            mp.trajectory_distribution(
                black_box(&x.params[..nw]),
                &cov,
                0.0,
                &x.init_pos[..DOF],
                &x.init_vel[..DOF],
                &x.times,
            )
            .expect("valid inputs")
        })
    });
}

// The macro generates an undocumented public function.
#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(movprim_benches, super::benches);
}
use group::movprim_benches;
criterion_main!(movprim_benches);
