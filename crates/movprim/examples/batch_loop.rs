//! Evaluates the benchmark batch (160 trajectories × 7 DoF, 100 steps) in a loop, for
//! profiling and CPU-time measurement with external tools on a shared machine, where
//! wall-clock benches are inflated by other processes:
//!
//! ```text
//! cargo build --release -p movprim --example batch_loop
//! perf stat -e task-clock target/release/examples/batch_loop promp 2000
//! ```
//!
//! Arguments: the generator (`promp`, `promp_learned`, `prodmp`, `prodmp_learned`, `dmp`)
//! and the number of calls. CPU time per call = task-clock / calls.

use movprim::{DmpConfig, MpCommon, MpConfig, ProDmpConfig, ProMpConfig};

const BATCH: usize = 160;
const DOF: usize = 7;

fn main() {
    let mut args = std::env::args().skip(1);
    let which = args.next().unwrap_or_else(|| "promp".to_owned());
    let calls: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(2000);
    let config = match which.as_str() {
        "promp" => MpConfig::Promp(ProMpConfig {
            common: MpCommon {
                num_dof: DOF,
                basis_bandwidth_factor: 2.0,
                ..MpCommon::promp()
            },
        }),
        "promp_learned" => MpConfig::Promp(ProMpConfig {
            common: MpCommon {
                num_dof: DOF,
                learn_tau: true,
                learn_delay: true,
                ..MpCommon::promp()
            },
        }),
        "prodmp" => MpConfig::Prodmp(ProDmpConfig {
            common: MpCommon {
                num_dof: DOF,
                ..MpCommon::prodmp()
            },
            ..Default::default()
        }),
        "prodmp_learned" => MpConfig::Prodmp(ProDmpConfig {
            common: MpCommon {
                num_dof: DOF,
                learn_tau: true,
                learn_delay: true,
                tau_bounds: Some((0.8, 1.5)),
                delay_bounds: Some((0.05, 0.15)),
                ..MpCommon::prodmp()
            },
            ..Default::default()
        }),
        "dmp" => MpConfig::Dmp(DmpConfig {
            common: MpCommon {
                num_dof: DOF,
                ..MpCommon::dmp()
            },
            ..Default::default()
        }),
        other => {
            eprintln!("unknown generator `{other}`");
            std::process::exit(2);
        }
    };
    let mp = config.build().expect("valid configuration");
    let (lo, hi) = mp.param_bounds();
    let np = mp.num_params();
    // Deterministic parameters: phase parameters mid-range, weights in [-0.5, 0.5).
    let params: Vec<f64> = (0..BATCH * np)
        .map(|i| {
            let j = i % np;
            if lo[j].is_finite() {
                0.5 * (lo[j] + hi[j])
            } else {
                ((i * 7919) % 1000) as f64 / 1000.0 - 0.5
            }
        })
        .collect();
    let init_pos = vec![0.1; BATCH * DOF];
    let init_vel = vec![0.0; BATCH * DOF];
    let times = mp.default_times().to_vec();
    let n = BATCH * times.len() * DOF;
    let (mut pos, mut vel) = (vec![0.0; n], vec![0.0; n]);
    for _ in 0..calls {
        mp.trajectories_into(
            &params, 0.0, &init_pos, &init_vel, &times, &mut pos, &mut vel,
        )
        .expect("valid inputs");
        std::hint::black_box(&pos);
    }
}
