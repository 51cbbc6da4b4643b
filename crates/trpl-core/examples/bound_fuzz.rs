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

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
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

struct Worst {
    label: String,
    states: usize,
    active: usize,
    worst: f64,
    over_1e9: usize,
    over_0: usize,
    old_returned: usize,
}

impl Worst {
    fn new(label: String) -> Self {
        Self {
            label,
            states: 0,
            active: 0,
            worst: f64::NEG_INFINITY,
            over_1e9: 0,
            over_0: 0,
            old_returned: 0,
        }
    }

    /// `is_old`: the projection returned the old value itself.
    fn add(&mut self, before: f64, after: f64, eps: f64, is_old: bool) {
        self.states += 1;
        if before > eps * (1.0 + 1e-9) {
            self.active += 1;
            if is_old {
                self.old_returned += 1;
            }
        }
        let rel = (after - eps) / eps;
        assert!(rel.is_finite(), "{}: non-finite part {after}", self.label);
        self.worst = self.worst.max(rel);
        if rel > 1e-9 {
            self.over_1e9 += 1;
        }
        if rel > 0.0 {
            self.over_0 += 1;
        }
    }

    fn print(&self) {
        println!(
            "| {} | {} | {} | {} | {:.2e} | {} | {} |",
            self.label,
            self.states,
            self.active,
            self.old_returned,
            self.worst,
            self.over_0,
            self.over_1e9
        );
    }
}

fn diag_batch(r: &mut ChaCha8Rng, kind: ProjectionKind, mean_w: &mut Worst, cov_w: &mut Worst) {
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
    for s in 0..n {
        let sl = |v: &[f64]| v[s * d..(s + 1) * d].to_vec();
        let (om, os) = (sl(&old_mean), sl(&old_std));
        let before_m = mean_part_diag(kind, &sl(&mean), &om, &os);
        let after_m = mean_part_diag(kind, &sl(p.proj_mean()), &om, &os);
        mean_w.add(before_m, after_m, cfg.eps_mean, sl(p.proj_mean()) == om);
        let before_c = cov_part_diag(kind, &sl(&std), &os);
        let after_c = cov_part_diag(kind, &sl(p.proj_std()), &os);
        cov_w.add(before_c, after_c, cfg.eps_cov, sl(p.proj_std()) == os);
    }
}

fn full_batch(
    r: &mut ChaCha8Rng,
    kind: ProjectionKind,
    max_d: usize,
    mean_w: &mut Worst,
    cov_w: &mut Worst,
) {
    let d = r.random_range(1..=max_d);
    let dd = d * d;
    let cfg = ProjectionConfig::new(kind, log_uniform(r, 1e-9, 1.0), log_uniform(r, 1e-9, 1.0));
    let n = BATCH / 4;
    let (mut mean, mut old_mean) = (vec![0.0; n * d], vec![0.0; n * d]);
    let (mut chol, mut old_chol) = (vec![0.0; n * dd], vec![0.0; n * dd]);
    for s in 0..n {
        let scale = log_uniform(r, 1e-7, 1e7);
        let mean_scale = log_uniform(r, 1e-8, 1e8);
        let lo = &mut old_chol[s * dd..(s + 1) * dd];
        let diag: Vec<f64> = (0..d).map(|_| scale * log_uniform(r, 0.1, 10.0)).collect();
        for i in 0..d {
            lo[i * d + i] = diag[i];
            for j in 0..i {
                lo[i * d + j] = 0.5 * diag[i] * normal(r) / (d as f64).sqrt();
            }
        }
        // New factor L = L_o M with M lower triangular (M = I for identical states).
        let ms = mode(r);
        let mut m = vec![0.0; dd];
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
    let Ok(p) = FullProjection::new(&cfg, d, &mean, &chol, &old_mean, &old_chol) else {
        // A generated factor whose diagonal rounded to zero: not a valid input, skip.
        return;
    };
    let mut scratch = FullScratch::new(d);
    for s in 0..n {
        let (om, oc) = (
            &old_mean[s * d..(s + 1) * d],
            &old_chol[s * dd..(s + 1) * dd],
        );
        let before_m = mean_part_full(kind, &mean[s * d..(s + 1) * d], om, oc, &mut scratch);
        let after_m = mean_part_full(
            kind,
            &p.proj_mean()[s * d..(s + 1) * d],
            om,
            oc,
            &mut scratch,
        );
        mean_w.add(
            before_m,
            after_m,
            cfg.eps_mean,
            &p.proj_mean()[s * d..(s + 1) * d] == om,
        );
        let before_c = cov_part_full(kind, &chol[s * dd..(s + 1) * dd], oc, &mut scratch);
        let proj = &p.proj_chol()[s * dd..(s + 1) * dd];
        let after_c = cov_part_full(kind, proj, oc, &mut scratch);
        cov_w.add(before_c, after_c, cfg.eps_cov, proj == oc);
    }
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
    // `BOUND_FUZZ_KINDS=W2-prec,Frobenius` runs only those kinds; each kind draws from a
    // generator of its own, so a kind's rows equal those of a run of all four.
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
    println!(
        "bound_fuzz: {diag_states} diagonal and {full_states} full states per kind \
         (full d ≤ {max_full_d}), seed {seed}"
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
        let mut r = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(8).wrapping_add(k as u64));
        let mut mw = Worst::new(format!("{name}, diag, mean"));
        let mut cw = Worst::new(format!("{name}, diag, cov"));
        while mw.states < diag_states {
            diag_batch(&mut r, kind, &mut mw, &mut cw);
        }
        mw.print();
        cw.print();
        let mut r = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(8).wrapping_add(4 + k as u64));
        let mut mw = Worst::new(format!("{name}, full, mean"));
        let mut cw = Worst::new(format!("{name}, full, cov"));
        while mw.states < full_states {
            full_batch(&mut r, kind, max_full_d, &mut mw, &mut cw);
        }
        if full_states > 0 {
            mw.print();
            cw.print();
        }
    }
}

fn serde_label(kind: ProjectionKind) -> &'static str {
    match kind {
        ProjectionKind::Kl => "KL",
        ProjectionKind::W2 => "W2",
        ProjectionKind::W2Prec => "W2-prec",
        ProjectionKind::Frobenius => "Frobenius",
    }
}
