//! Paired bench: black-box episodes of a training run's first iterations against a raw
//! replay of exactly their physics.
//!
//! For every task of the reproduction tables it
//! 1. builds the black-box task as the table's BBRL-TRPL column configures it (the
//!    movement-primitive rows `basis_functions`, `zero_basis`, `zero_goal_basis` and
//!    `weight_scale` of `configs/tableN/bbrl_trpl.toml` applied to the task's defaults,
//!    as `bbrl train` does);
//! 2. draws one batch of parameter vectors from the initial policy: N(0, σ²) per
//!    parameter with σ the table's `initial_std` (the policy network's initial mean
//!    output is close to 0: its last layer is scaled by 0.01; the bench replicates this
//!    distribution rather than building the network), with contexts and episode seeds
//!    from the task;
//! 3. runs the batch once through `run_episodes_traced`, which records every substep's
//!    controls (and mocap poses, and beer pong's pinned ball) from the state after the
//!    reset, checks that its outcomes equal `run_episodes`' and that replaying each
//!    trace with bare `mj_step` on a fresh data ends in bit-identical `qpos`;
//! 4. times, alternately and `--pairs` times, the executor (`run_episodes`, everything a
//!    training run does per episode: reset, trajectory, tracking, rewards) and the raw
//!    replay of the same traces (set the post-reset state, copy controls, `mj_step`), on
//!    the same number of threads.
//!
//! The ratio is raw time / executor time per pair (1.0: the executor runs at the speed of
//! its physics). The executor's time includes the reset (for Meta-World also its 250
//! hand-reset substeps), the raw replay's does not.
//!
//! ```text
//! cargo bench -p bbrl-envs --bench paired -- [--pairs 10] [--batch 32] [--threads 1,2]
//!     [--tasks beer_pong_bb,hopper_jump_bb]
//! ```
//! It prints the load average and one markdown table.

use std::path::PathBuf;
use std::time::Instant;

use envs::sim::SimTrace;
use envs::{EpisodeJob, EpisodicBatchEnv};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

/// The tasks and the table file whose BBRL-TRPL column configures them.
const TASKS: &[(&str, &str)] = &[
    ("reacher5d_dense_bb", "table1"),
    ("reacher5d_sparse_bb", "table1"),
    ("box_pushing_dense_bb", "table2"),
    ("box_pushing_temporal_sparse_bb", "table2"),
    ("box_pushing_temporal_spatial_sparse_bb", "table2"),
    ("hopper_jump_bb", "table4"),
    ("beer_pong_bb", "table5"),
    ("table_tennis_4d_bb", "table6"),
    ("metaworld_reach_bb", "table3"),
    ("metaworld_push_bb", "table3"),
    ("metaworld_door_open_bb", "table3"),
    ("metaworld_peg_insert_side_bb", "table3"),
];

struct Args {
    pairs: usize,
    batch: usize,
    threads: Vec<usize>,
    tasks: Option<Vec<String>>,
}

fn parse_args() -> Args {
    let mut a = Args {
        pairs: 10,
        batch: 32,
        threads: vec![1, 2],
        tasks: None,
    };
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    let value = |i: usize, name: &str| -> String {
        argv.get(i + 1)
            .cloned()
            .unwrap_or_else(|| panic!("{name} needs a value"))
    };
    while i < argv.len() {
        match argv[i].as_str() {
            "--pairs" => {
                a.pairs = value(i, "--pairs").parse().expect("--pairs: a number");
                i += 1;
            }
            "--batch" => {
                a.batch = value(i, "--batch").parse().expect("--batch: a number");
                i += 1;
            }
            "--threads" => {
                a.threads = value(i, "--threads")
                    .split(',')
                    .map(|t| t.parse().expect("--threads: numbers separated by commas"))
                    .collect();
                i += 1;
            }
            "--tasks" => {
                a.tasks = Some(value(i, "--tasks").split(',').map(str::to_string).collect());
                i += 1;
            }
            // `cargo bench` passes `--bench`; anything else is a filter it may add.
            _ => {}
        }
        i += 1;
    }
    assert!(
        a.pairs >= 1 && a.batch >= 1,
        "--pairs and --batch must be positive"
    );
    a
}

/// The `[hyper]` rows of a table's BBRL-TRPL file the task setup reads.
struct Rows {
    basis: Option<usize>,
    zero_start: Option<usize>,
    zero_goal: Option<usize>,
    weight_scale: Option<f64>,
    initial_std: f64,
}

fn rows(table: &str) -> Rows {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../configs")
        .join(table)
        .join("bbrl_trpl.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let doc: toml::Table = text
        .parse()
        .unwrap_or_else(|e| panic!("parsing {}: {e}", path.display()));
    let hyper = doc
        .get("hyper")
        .and_then(|h| h.as_table())
        .unwrap_or_else(|| panic!("{} has no [hyper]", path.display()));
    let int = |k: &str| {
        hyper
            .get(k)
            .and_then(|v| v.as_integer())
            .map(|n| n as usize)
    };
    let float = |k: &str| {
        hyper
            .get(k)
            .and_then(|v| v.as_float().or(v.as_integer().map(|n| n as f64)))
    };
    Rows {
        basis: int("basis_functions"),
        zero_start: int("zero_basis"),
        zero_goal: int("zero_goal_basis"),
        weight_scale: float("weight_scale"),
        initial_std: float("initial_std").unwrap_or(1.0),
    }
}

fn build(name: &str, rows: &Rows, threads: usize) -> Box<dyn EpisodicBatchEnv> {
    let config = envs::default_config(name).expect("registered task");
    let mut bb = envs::default_black_box(&config);
    let (basis, zero_start, zero_goal) = bb.mp.basis_counts();
    bb.mp = bb.mp.with_basis_counts(
        rows.basis.unwrap_or(basis),
        rows.zero_start.unwrap_or(zero_start),
        rows.zero_goal.unwrap_or(zero_goal),
    );
    if let Some(scale) = rows.weight_scale {
        bb.mp = bb.mp.with_weight_scale(scale);
    }
    envs::make_episodic_with(name, &config, bb, threads).expect("the table's task builds")
}

/// `batch` jobs with parameters N(0, std²), episode seeds 1000 + k (the recipe
/// `tests/episode_jobs.rs` keeps the hash of).
fn initial_policy_jobs(env: &dyn EpisodicBatchEnv, batch: usize, std: f64) -> Vec<EpisodeJob> {
    let seeds: Vec<u64> = (0..batch as u64).map(|k| 1_000 + k).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    EpisodeJob::batch(env, &seeds, |_| {
        let z: f64 = StandardNormal.sample(&mut rng);
        std * z
    })
    .expect("contexts")
}

fn replay_all(pool: &rayon::ThreadPool, traces: &[&SimTrace]) -> f64 {
    pool.install(|| {
        traces
            .par_iter()
            .map_init(
                || None,
                |data: &mut Option<_>, t| {
                    let d = match data {
                        Some(d) => d,
                        None => data.insert(t.new_data().expect("data")),
                    };
                    t.replay_on(d).expect("replay");
                    d.qpos()[0]
                },
            )
            .sum()
    })
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn main() {
    let args = parse_args();
    println!(
        "paired bench: {} pairs, batch {}, threads {:?}, load average at start {}",
        args.pairs,
        args.batch,
        args.threads,
        load()
    );
    println!();
    println!(
        "| task | threads | simulated / rejected | steps per episode | executor episodes/s \
         | raw episodes/s | ratio median | ratio min | ratio max |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for &(name, table) in TASKS {
        if let Some(only) = &args.tasks
            && !only.iter().any(|t| t == name)
        {
            continue;
        }
        let rows = rows(table);
        for &threads in &args.threads {
            let env = build(name, &rows, threads);
            let jobs = initial_policy_jobs(&*env, args.batch, rows.initial_std);
            let traced = env.run_episodes_traced(&jobs).expect("traced episodes");
            let plain = env.run_episodes(&jobs).expect("episodes");
            for (k, (t, p)) in traced.iter().zip(&plain).enumerate() {
                assert_eq!(
                    &t.outcome, p,
                    "{name}: tracing changed episode {k}'s outcome"
                );
            }
            let traces: Vec<&SimTrace> = traced.iter().filter_map(|t| t.trace.as_ref()).collect();
            for (k, t) in traces.iter().enumerate() {
                let end = t.replay().expect("replay");
                let same = end.len() == t.final_qpos.len()
                    && end
                        .iter()
                        .zip(&t.final_qpos)
                        .all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(
                    same,
                    "{name}: the raw replay of simulated episode {k} must end in the \
                     executor's qpos, bit for bit"
                );
            }
            let steps: usize = plain.iter().map(|o| o.steps).sum();
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            // One unmeasured round of each, then the pairs.
            std::hint::black_box(env.run_episodes(&jobs).expect("episodes"));
            std::hint::black_box(replay_all(&pool, &traces));
            let (mut env_rate, mut raw_rate, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
            for _ in 0..args.pairs {
                let t0 = Instant::now();
                std::hint::black_box(env.run_episodes(&jobs).expect("episodes"));
                let t_env = t0.elapsed().as_secs_f64();
                let t0 = Instant::now();
                std::hint::black_box(replay_all(&pool, &traces));
                let t_raw = t0.elapsed().as_secs_f64();
                env_rate.push(jobs.len() as f64 / t_env);
                raw_rate.push(jobs.len() as f64 / t_raw);
                ratio.push(t_raw / t_env);
            }
            let (lo, hi) = ratio
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(l, h), &r| (l.min(r), h.max(r)));
            println!(
                "| {name} | {threads} | {} / {} | {:.0} | {:.1} | {:.1} | {:.3} | {:.3} | {:.3} |",
                traces.len(),
                jobs.len() - traces.len(),
                steps as f64 / jobs.len() as f64,
                median(&mut env_rate),
                median(&mut raw_rate),
                median(&mut ratio),
                lo,
                hi
            );
        }
    }
    println!();
    println!("load average at the end {}", load());
}
