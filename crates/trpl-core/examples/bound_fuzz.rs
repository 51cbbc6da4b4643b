//! Bound fuzzing: projects many random hard states and reports, per projection kind,
//! covariance type and part, the worst relative excess `(part_after − ε)/ε` of the
//! divergence of the projected Gaussian from the old one (re-evaluated from the returned
//! values with the crate's divergence functions, as the JSON front door reports it).
//!
//! ```text
//! cargo run --release -p trpl-core --example bound_fuzz -- 1000000 [full_states] [seed]
//! ```
//!
//! The first argument is the number of diagonal states per projection kind (default
//! 100 000), the second the number of full-covariance states per kind (default a tenth of
//! the first), the third the seed (default 23). `BOUND_FUZZ_KINDS` (e.g. `W2-prec,Frobenius`)
//! restricts the run to some kinds, `BOUND_FUZZ_FULL_MAX_D` the full covariances'
//! dimension (default 64). The states are those of the property test
//! `tests/properties.rs::bounds_hold_on_hard_inputs`, in larger numbers: dimensions 1–64,
//! standard deviations log-uniform over [1e-8, 1e8] (full factors: a log-uniform scale with
//! a spread of up to 10² between directions and correlated off-diagonal entries), means at
//! scales 1e-8…1e8, bounds log-uniform over [1e-9, 1]; a tenth of the states equal the old
//! Gaussian, a fifth are tiny perturbations of it (relative 1e-16…1e-4), the rest moderate
//! to large changes.
//!
//! Batches run in parallel on the rayon pool (`RAYON_NUM_THREADS`); batch `b` of a kind
//! draws from stream `b` of that kind's generator, and tallies merge by sums and maxima, so
//! the table does not depend on the thread count. `BOUND_FUZZ_MAX_SECONDS` caps the time per
//! kind and covariance type (the rows then give the states actually run, the first ones of
//! the full run); `BOUND_FUZZ_CHECK_BEFORE=1` re-evaluates the full covariance part before
//! projection (otherwise taken from the projection's step record) and asserts the two agree.
//!
//! `BOUND_FUZZ_RESUME=<file>` makes a long run resumable: after every round the tallies so
//! far and the next batch of each kind and covariance type are written to the file
//! (atomically, through a temporary file and a rename), and a run started with the same
//! file, seed, state counts and `BOUND_FUZZ_FULL_MAX_D` continues from there. Batches are
//! a function of their index alone, so the final table equals that of an uninterrupted run.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use trpl_core::divergence::FullScratch;
use trpl_core::{
    DiagProjection, FullProjection, ProjectionConfig, ProjectionKind, cov_part_diag, cov_part_full,
    mean_part_diag, mean_part_full,
};

const KINDS: [ProjectionKind; 4] = [
    ProjectionKind::Kl,
    ProjectionKind::W2,
    ProjectionKind::W2Prec,
    ProjectionKind::Frobenius,
];

/// States per batch (one dimension and one bound pair per batch).
const BATCH: usize = 32;

fn log_uniform(r: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    10f64.powf(r.random_range(lo.log10()..hi.log10()))
}

fn normal(r: &mut ChaCha8Rng) -> f64 {
    // Box–Muller; the generator only needs to be deterministic, not fast.
    let u1: f64 = r.random_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = r.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// How a state's new Gaussian relates to its old one.
#[derive(Clone, Copy)]
enum Mode {
    Same,
    Tiny(f64),
    Change(f64),
}

fn mode(r: &mut ChaCha8Rng) -> Mode {
    let u: f64 = r.random();
    if u < 0.1 {
        Mode::Same
    } else if u < 0.3 {
        Mode::Tiny(log_uniform(r, 1e-16, 1e-4))
    } else {
        Mode::Change(log_uniform(r, 1e-3, 3.0))
    }
}

fn perturb_mean(r: &mut ChaCha8Rng, m: Mode, old: f64, std: f64) -> f64 {
    match m {
        Mode::Same => old,
        Mode::Tiny(s) => {
            // Relative to the old mean's own magnitude or to its std, whichever is larger.
            let scale = old.abs().max(std);
            old + s * scale * normal(r)
        }
        Mode::Change(s) => old + s * std * normal(r),
    }
}

fn clamp_std(s: f64) -> f64 {
    s.clamp(1e-8, 1e8)
}

/// The tally of one projection kind, covariance type and part. Tallies of disjoint sets of
/// states merge by sums and a maximum, so the result does not depend on how the states
/// were split between threads.
#[derive(Clone, Copy, PartialEq, Debug)]
struct Worst {
    states: usize,
    active: usize,
    worst: f64,
    over_1e9: usize,
    over_0: usize,
    old_returned: usize,
}

impl Default for Worst {
    fn default() -> Self {
        Self {
            states: 0,
            active: 0,
            worst: f64::NEG_INFINITY,
            over_1e9: 0,
            over_0: 0,
            old_returned: 0,
        }
    }
}

impl Worst {
    /// `active`: the part before projection exceeded `eps (1 + 1e-9)`; `is_old`: the
    /// projection returned the old value itself.
    fn add(&mut self, active: bool, after: f64, eps: f64, is_old: bool, what: &str) {
        self.states += 1;
        if active {
            self.active += 1;
            if is_old {
                self.old_returned += 1;
            }
        }
        let rel = (after - eps) / eps;
        assert!(rel.is_finite(), "{what}: non-finite part {after}");
        self.worst = self.worst.max(rel);
        if rel > 1e-9 {
            self.over_1e9 += 1;
        }
        if rel > 0.0 {
            self.over_0 += 1;
        }
    }

    fn merge(mut self, o: Self) -> Self {
        self.states += o.states;
        self.active += o.active;
        self.worst = self.worst.max(o.worst);
        self.over_1e9 += o.over_1e9;
        self.over_0 += o.over_0;
        self.old_returned += o.old_returned;
        self
    }

    fn print(&self, label: &str) {
        println!(
            "| {label} | {} | {} | {} | {:.2e} | {} | {} |",
            self.states, self.active, self.old_returned, self.worst, self.over_0, self.over_1e9
        );
    }
}

/// Mean and covariance tallies of a batch or a set of batches.
type Tally = (Worst, Worst);

impl Worst {
    /// The tally as JSON (the maximum by its bits, so that -inf and every value survive).
    fn to_json(self) -> serde_json::Value {
        serde_json::json!({
            "states": self.states, "active": self.active, "worst_bits": self.worst.to_bits(),
            "over_1e9": self.over_1e9, "over_0": self.over_0, "old_returned": self.old_returned,
        })
    }

    fn from_json(v: &serde_json::Value) -> Option<Self> {
        let n = |k: &str| v[k].as_u64().map(|x| x as usize);
        Some(Self {
            states: n("states")?,
            active: n("active")?,
            worst: f64::from_bits(v["worst_bits"].as_u64()?),
            over_1e9: n("over_1e9")?,
            over_0: n("over_0")?,
            old_returned: n("old_returned")?,
        })
    }
}

/// Where a resumable run keeps its progress (`BOUND_FUZZ_RESUME`): one entry per kind and
/// covariance type, keyed by its label and the run's parameters.
struct Resume {
    path: std::path::PathBuf,
    entries: serde_json::Map<String, serde_json::Value>,
}

impl Resume {
    fn open(path: std::path::PathBuf) -> Self {
        let entries = match std::fs::read_to_string(&path) {
            Ok(text) => match serde_json::from_str::<serde_json::Value>(&text) {
                Ok(serde_json::Value::Object(m)) => m,
                _ => {
                    eprintln!("{}: not a bound_fuzz progress file", path.display());
                    std::process::exit(2);
                }
            },
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => serde_json::Map::new(),
            Err(e) => {
                eprintln!("{}: {e}", path.display());
                std::process::exit(2);
            }
        };
        Self { path, entries }
    }

    /// The next batch and the tally so far of `key`, if the file has them.
    fn get(&self, key: &str) -> Option<(u64, Tally)> {
        let e = self.entries.get(key)?;
        let parsed = (|| {
            Some((
                e["next_batch"].as_u64()?,
                (Worst::from_json(&e["mean"])?, Worst::from_json(&e["cov"])?),
            ))
        })();
        if parsed.is_none() {
            eprintln!("{}: entry `{key}` is damaged", self.path.display());
            std::process::exit(2);
        }
        parsed
    }

    fn set(&mut self, key: &str, next: u64, t: Tally) {
        self.entries.insert(
            key.to_string(),
            serde_json::json!({"next_batch": next, "mean": t.0.to_json(), "cov": t.1.to_json()}),
        );
        let tmp = self.path.with_extension("tmp");
        let body = serde_json::to_string_pretty(&self.entries).expect("JSON") + "\n";
        if let Err(e) = std::fs::write(&tmp, body).and_then(|()| std::fs::rename(&tmp, &self.path))
        {
            eprintln!("{}: {e}", self.path.display());
            std::process::exit(2);
        }
    }
}

fn merge(a: Tally, b: Tally) -> Tally {
    (a.0.merge(b.0), a.1.merge(b.1))
}

fn diag_batch(r: &mut ChaCha8Rng, kind: ProjectionKind) -> Tally {
    let d = r.random_range(1..=64usize);
    let cfg = ProjectionConfig::new(kind, log_uniform(r, 1e-9, 1.0), log_uniform(r, 1e-9, 1.0));
    let n = BATCH;
    let (mut mean, mut std, mut old_mean, mut old_std) = (
        vec![0.0; n * d],
        vec![0.0; n * d],
        vec![0.0; n * d],
        vec![0.0; n * d],
    );
    for s in 0..n {
        let mm = mode(r);
        let ms = mode(r);
        let mean_scale = log_uniform(r, 1e-8, 1e8);
        for i in s * d..(s + 1) * d {
            old_std[i] = log_uniform(r, 1e-8, 1e8);
            old_mean[i] = mean_scale * normal(r);
            mean[i] = perturb_mean(r, mm, old_mean[i], old_std[i]);
            std[i] = clamp_std(match ms {
                Mode::Same => old_std[i],
                Mode::Tiny(e) => old_std[i] * (1.0 + e * normal(r)),
                Mode::Change(e) => old_std[i] * (e * normal(r)).exp(),
            });
        }
    }
    let p =
        DiagProjection::new(&cfg, d, &mean, &std, &old_mean, &old_std).expect("valid fuzz input");
    let (mut mw, mut cw) = (Worst::default(), Worst::default());
    for s in 0..n {
        fn row(v: &[f64], s: usize, d: usize) -> &[f64] {
            &v[s * d..(s + 1) * d]
        }
        let sl = |v| row(v, s, d);
        let (om, os) = (sl(&old_mean), sl(&old_std));
        let (pm, ps) = (sl(p.proj_mean()), sl(p.proj_std()));
        // The diagonal parts before projection are cheap: evaluated independently.
        let before_m = mean_part_diag(kind, sl(&mean), om, os);
        let after_m = mean_part_diag(kind, pm, om, os);
        let active = before_m > cfg.eps_mean * (1.0 + 1e-9);
        mw.add(active, after_m, cfg.eps_mean, pm == om, "diag mean");
        let before_c = cov_part_diag(kind, sl(&std), os);
        let after_c = cov_part_diag(kind, ps, os);
        let active = before_c > cfg.eps_cov * (1.0 + 1e-9);
        cw.add(active, after_c, cfg.eps_cov, ps == os, "diag cov");
    }
    (mw, cw)
}

/// States per full-covariance batch.
const FULL_BATCH: usize = BATCH / 4;

/// `None` when a generated factor is not a valid input (a diagonal entry rounded to zero).
fn full_batch(
    r: &mut ChaCha8Rng,
    kind: ProjectionKind,
    max_d: usize,
    check_before: bool,
) -> Option<Tally> {
    let d = r.random_range(1..=max_d);
    let dd = d * d;
    let cfg = ProjectionConfig::new(kind, log_uniform(r, 1e-9, 1.0), log_uniform(r, 1e-9, 1.0));
    let n = FULL_BATCH;
    let (mut mean, mut old_mean) = (vec![0.0; n * d], vec![0.0; n * d]);
    let (mut chol, mut old_chol) = (vec![0.0; n * dd], vec![0.0; n * dd]);
    let mut m = vec![0.0; dd];
    let mut diag = vec![0.0; d];
    for s in 0..n {
        let scale = log_uniform(r, 1e-7, 1e7);
        let mean_scale = log_uniform(r, 1e-8, 1e8);
        let lo = &mut old_chol[s * dd..(s + 1) * dd];
        for x in diag.iter_mut() {
            *x = scale * log_uniform(r, 0.1, 10.0);
        }
        for i in 0..d {
            lo[i * d + i] = diag[i];
            for j in 0..i {
                lo[i * d + j] = 0.5 * diag[i] * normal(r) / (d as f64).sqrt();
            }
        }
        // New factor L = L_o M with M lower triangular (M = I for identical states).
        let ms = mode(r);
        m.fill(0.0);
        for i in 0..d {
            for j in 0..=i {
                let delta = match ms {
                    Mode::Same => 0.0,
                    Mode::Tiny(e) => e * normal(r),
                    Mode::Change(e) => e * normal(r) / (d as f64).sqrt(),
                };
                m[i * d + j] = if i == j {
                    match ms {
                        Mode::Change(e) => (e * normal(r)).exp().clamp(1e-3, 1e3),
                        _ => 1.0 + delta,
                    }
                } else {
                    delta
                };
            }
        }
        let ln = &mut chol[s * dd..(s + 1) * dd];
        for i in 0..d {
            for j in 0..=i {
                ln[i * d + j] = (j..=i).map(|k| lo[i * d + k] * m[k * d + j]).sum();
            }
        }
        let mm = mode(r);
        for i in s * d..(s + 1) * d {
            old_mean[i] = mean_scale * normal(r);
            mean[i] = perturb_mean(r, mm, old_mean[i], scale);
        }
    }
    let p = FullProjection::new(&cfg, d, &mean, &chol, &old_mean, &old_chol).ok()?;
    let mut scratch = FullScratch::new(d);
    let (mut mw, mut cw) = (Worst::default(), Worst::default());
    for s in 0..n {
        let (om, oc) = (
            &old_mean[s * d..(s + 1) * d],
            &old_chol[s * dd..(s + 1) * dd],
        );
        let pm = &p.proj_mean()[s * d..(s + 1) * d];
        let before_m = mean_part_full(kind, &mean[s * d..(s + 1) * d], om, oc, &mut scratch);
        let after_m = mean_part_full(kind, pm, om, oc, &mut scratch);
        let active = before_m > cfg.eps_mean * (1.0 + 1e-9);
        mw.add(active, after_m, cfg.eps_mean, pm == om, "full mean");
        // The covariance part before projection only decides the "active" column; it is the
        // projection's own record (`CovStep::part`, the same function of the same input),
        // which saves two matrix square roots per W2 state. `BOUND_FUZZ_CHECK_BEFORE=1`
        // re-evaluates it with `cov_part_full` and asserts that the two are equal.
        let step = &p.cov_steps()[s];
        if check_before {
            let before = cov_part_full(kind, &chol[s * dd..(s + 1) * dd], oc, &mut scratch);
            assert_eq!(
                before.to_bits(),
                step.part.to_bits(),
                "{kind:?} full cov, d = {d}: part before {before} vs the step's {}",
                step.part
            );
        }
        let active = step.part > cfg.eps_cov * (1.0 + 1e-9);
        let proj = &p.proj_chol()[s * dd..(s + 1) * dd];
        let after_c = cov_part_full(kind, proj, oc, &mut scratch);
        cw.add(active, after_c, cfg.eps_cov, proj == oc, "full cov");
    }
    Some((mw, cw))
}

/// Runs batches `0, 1, 2, …` (batch `b` draws from stream `b` of a generator seeded with
/// `seed`, so every batch is the same whichever thread runs it), in parallel, until
/// `target` states are tallied; `batch` returns `None` for a skipped batch. The batches run
/// are always the shortest prefix that reaches `target`, independent of the thread count and
/// of the rounds in which progress is reported.
///
/// With `max_seconds`, no new round starts once that much time has passed: the tally then
/// covers the first batches only (still a prefix, so a run of exactly that many states
/// reproduces it).
///
/// With `resume`, the run starts from the entry `key` of the progress file (if present)
/// and writes its progress there after every round.
#[allow(clippy::too_many_arguments)]
fn run(
    target: usize,
    per_batch: usize,
    seed: u64,
    label: &str,
    max_seconds: Option<f64>,
    mut resume: Option<(&mut Resume, String)>,
    batch: impl Fn(&mut ChaCha8Rng) -> Option<Tally> + Sync,
) -> Tally {
    let start = std::time::Instant::now();
    let mut total = (Worst::default(), Worst::default());
    let mut next = 0u64;
    if let Some((file, key)) = &resume
        && let Some((n, t)) = file.get(key)
    {
        (next, total) = (n, t);
        eprintln!(
            "{label}: resuming at batch {next}, {} states done",
            total.0.states
        );
    }
    // Progress is reported about every 1 % (or every 500 batches, whichever is smaller).
    let round = (target / per_batch / 100).clamp(1, 500);
    while total.0.states < target {
        if max_seconds.is_some_and(|m| start.elapsed().as_secs_f64() >= m) {
            eprintln!(
                "{label}: time budget reached after {} states",
                total.0.states
            );
            break;
        }
        let need = (target - total.0.states).div_ceil(per_batch).min(round) as u64;
        let got = (next..next + need)
            .into_par_iter()
            .map(|b| {
                let mut r = ChaCha8Rng::seed_from_u64(seed);
                r.set_stream(b);
                batch(&mut r).unwrap_or_default()
            })
            .reduce(|| (Worst::default(), Worst::default()), merge);
        total = merge(total, got);
        next += need;
        if let Some((file, key)) = &mut resume {
            file.set(key, next, total);
        }
        eprintln!(
            "{label}: {} / {target} states, {:.1} s",
            total.0.states,
            start.elapsed().as_secs_f64()
        );
    }
    eprintln!(
        "{label}: done, {} states in {:.1} s",
        total.0.states,
        start.elapsed().as_secs_f64()
    );
    total
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let parse = |i: usize, default: u64| -> u64 {
        args.get(i)
            .map(|a| a.parse().expect("arguments are integers"))
            .unwrap_or(default)
    };
    let diag_states = parse(0, 100_000) as usize;
    let full_states = parse(1, diag_states as u64 / 10) as usize;
    let seed = parse(2, 23);
    let max_full_d: usize = std::env::var("BOUND_FUZZ_FULL_MAX_D")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64);
    let check_before = std::env::var("BOUND_FUZZ_CHECK_BEFORE").is_ok_and(|v| v == "1");
    // `BOUND_FUZZ_MAX_SECONDS=1800`: a time budget per kind and covariance type.
    let max_seconds: Option<f64> = std::env::var("BOUND_FUZZ_MAX_SECONDS").ok().map(|v| {
        v.parse()
            .expect("BOUND_FUZZ_MAX_SECONDS is a number of seconds")
    });
    // `BOUND_FUZZ_KINDS=W2-prec,Frobenius` runs only those kinds; each kind draws from
    // generators of its own, so a kind's rows equal those of a run of all four.
    let only: Option<Vec<String>> = std::env::var("BOUND_FUZZ_KINDS")
        .ok()
        .map(|v| v.split(',').map(|k| k.trim().to_lowercase()).collect());
    if let Some(only) = &only {
        let known: Vec<String> = KINDS
            .iter()
            .map(|k| serde_label(*k).to_lowercase())
            .collect();
        if let Some(k) = only.iter().find(|k| !known.contains(k)) {
            eprintln!("BOUND_FUZZ_KINDS: unknown kind `{k}` (known: KL, W2, W2-prec, Frobenius)");
            std::process::exit(2);
        }
    }
    let mut resume =
        std::env::var_os("BOUND_FUZZ_RESUME").map(|p| Resume::open(std::path::PathBuf::from(p)));
    // The progress of one kind and covariance type, keyed so that a run with other
    // parameters does not pick it up.
    let key = |label: &str, states: usize| {
        format!("{label}; seed {seed}; states {states}; full d <= {max_full_d}")
    };
    let start = std::time::Instant::now();
    println!(
        "bound_fuzz: {diag_states} diagonal and {full_states} full states per kind \
         (full d ≤ {max_full_d}), seed {seed}, {} threads",
        rayon::current_num_threads()
    );
    println!(
        "| projection, covariance, part | states | active | old returned | worst relative excess | > 0 | > 1e-9 |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    for (k, kind) in KINDS.into_iter().enumerate() {
        let name = serde_label(kind);
        if only
            .as_ref()
            .is_some_and(|o| !o.contains(&name.to_lowercase()))
        {
            continue;
        }
        let k = k as u64;
        if diag_states > 0 {
            let label = format!("{name}, diag");
            let resume = resume.as_mut().map(|f| (f, key(&label, diag_states)));
            let (mw, cw) = run(
                diag_states,
                BATCH,
                seed * 8 + k,
                &label,
                max_seconds,
                resume,
                |r| Some(diag_batch(r, kind)),
            );
            mw.print(&format!("{label}, mean"));
            cw.print(&format!("{label}, cov"));
        }
        if full_states > 0 {
            let label = format!("{name}, full");
            let resume = resume.as_mut().map(|f| (f, key(&label, full_states)));
            let (mw, cw) = run(
                full_states,
                FULL_BATCH,
                seed * 8 + 4 + k,
                &label,
                max_seconds,
                resume,
                |r| full_batch(r, kind, max_full_d, check_before),
            );
            mw.print(&format!("{label}, mean"));
            cw.print(&format!("{label}, cov"));
        }
    }
    println!("wall time {:.1} s", start.elapsed().as_secs_f64());
}

fn serde_label(kind: ProjectionKind) -> &'static str {
    match kind {
        ProjectionKind::Kl => "KL",
        ProjectionKind::W2 => "W2",
        ProjectionKind::W2Prec => "W2-prec",
        ProjectionKind::Frobenius => "Frobenius",
    }
}
