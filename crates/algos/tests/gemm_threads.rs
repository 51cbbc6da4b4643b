//! PPO and NDP on box pushing give bit-identical metrics and parameters with one and two
//! threads, for the rollout's rayon pool and for the matrix products' own pool together.
//!
//! The GEMM under burn's ndarray backend (`matrixmultiply` with `threading`) reads its
//! thread count once per process from `MATMUL_NUM_THREADS`, so the test runs itself
//! twice as a child process, once with `MATMUL_NUM_THREADS=1` and a 1-thread rayon pool
//! and once with 2 and 2, and compares a digest of both runs. The networks are Table 2's
//! [256, 256] and the minibatches have at least 160 rows, so that the products are large
//! enough for `matrixmultiply` to split them over both threads.

use std::process::Command;

use algos::checkpoint::{ArrayData, State};
use algos::ndp::Ndp;
use algos::ppo::Ppo;
use algos::{IterationRecord, NdpConfig, PpoConfig};

/// Set in the child processes; its value is the thread count of both pools.
const CHILD_ENV: &str = "ALGOS_GEMM_THREADS_CHILD";
const CHILD_TEST: &str = "child_digest";
const DIGEST_PREFIX: &str = "gemm-threads digest: ";
const ITERATIONS: u64 = 2;
const COPIES: usize = 16;
const STEPS_PER_COPY: usize = 100;

fn ppo_config() -> PpoConfig {
    PpoConfig {
        number_samples: COPIES * STEPS_PER_COPY,
        num_envs: COPIES,
        // 400-row minibatches, as in Table 2.
        number_minibatches: 4,
        epochs: 2,
        epochs_critic: 2,
        ..PpoConfig::default()
    }
}

/// 64-bit FNV-1a over the exact bits of everything a run produced.
struct Fnv(u64);

impl Fnv {
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }

    fn records(&mut self, recs: &[IterationRecord]) {
        for r in recs {
            self.bytes(&r.iteration.to_le_bytes());
            for (name, v) in r.deterministic_entries() {
                self.bytes(name.as_bytes());
                self.bytes(&v.to_bits().to_le_bytes());
            }
        }
    }

    fn state(&mut self, s: &State) {
        for a in &s.arrays {
            self.bytes(a.name.as_bytes());
            match &a.data {
                ArrayData::F32(v) => v
                    .iter()
                    .for_each(|x| self.bytes(&x.to_bits().to_le_bytes())),
                ArrayData::F64(v) => v
                    .iter()
                    .for_each(|x| self.bytes(&x.to_bits().to_le_bytes())),
            }
        }
        for (name, v) in &s.ints {
            self.bytes(name.as_bytes());
            self.bytes(&v.to_le_bytes());
        }
    }
}

fn ppo_run(h: &mut Fnv) {
    let cfg = ppo_config();
    let mut env = envs::make_vec_env("box_pushing_dense", cfg.num_envs).expect("box pushing");
    let (od, ad) = (env.spec().obs_dim, env.spec().act_dim);
    let mut ppo = Ppo::new(cfg, od, ad, 7).unwrap();
    let recs: Vec<_> = (0..ITERATIONS)
        .map(|_| ppo.run_iteration(env.as_mut()).unwrap())
        .collect();
    h.records(&recs);
    h.state(&ppo.export_state());
}

fn ndp_run(h: &mut Fnv) {
    let cfg = NdpConfig {
        ppo: PpoConfig {
            // 320 segments of 5 steps: 2 minibatches of 160 segments.
            number_minibatches: 2,
            ..ppo_config()
        },
        ..NdpConfig::default()
    };
    let mut env = envs::make_vec_env("box_pushing_dense", cfg.ppo.num_envs).expect("box pushing");
    let (od, ad, dt) = (env.spec().obs_dim, env.spec().act_dim, env.spec().dt);
    let controller = env.controller().expect("box pushing has a controller");
    let mut ndp = Ndp::new(cfg, od, ad, controller, dt, 7).unwrap();
    let recs: Vec<_> = (0..ITERATIONS)
        .map(|_| ndp.run_iteration(env.as_mut()).unwrap())
        .collect();
    h.records(&recs);
    h.state(&ndp.export_state());
}

/// Runs in the child processes only: prints the digest of a PPO and an NDP run.
#[test]
fn child_digest() {
    let Ok(threads) = std::env::var(CHILD_ENV) else {
        return;
    };
    let threads: usize = threads.parse().expect("thread count");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    pool.install(|| {
        ppo_run(&mut h);
        ndp_run(&mut h);
    });
    println!("{DIGEST_PREFIX}{:016x}", h.0);
}

fn digest_with(threads: usize) -> String {
    let out = Command::new(std::env::current_exe().unwrap())
        .args([CHILD_TEST, "--exact", "--nocapture", "--test-threads", "1"])
        .env(CHILD_ENV, threads.to_string())
        .env("MATMUL_NUM_THREADS", threads.to_string())
        .output()
        .expect("the test binary runs itself");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "child with {threads} threads failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
        .lines()
        .find_map(|l| l.split_once(DIGEST_PREFIX).map(|(_, d)| d.trim()))
        .unwrap_or_else(|| panic!("no digest from the child with {threads} threads:\n{stdout}"))
        .to_string()
}

#[test]
fn ppo_and_ndp_are_bit_identical_with_one_and_two_gemm_threads() {
    if std::env::var(CHILD_ENV).is_ok() {
        return;
    }
    let one = digest_with(1);
    let two = digest_with(2);
    assert_eq!(one.len(), 16, "digest {one}");
    assert_eq!(
        one, two,
        "1 thread: {one}, 2 threads: {two}: results depend on the thread count"
    );
}
