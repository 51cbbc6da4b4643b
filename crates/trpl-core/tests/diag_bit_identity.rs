//! The diagonal projections are pinned to the safeguarded reference of commit 26434c6
//! ("projections meet their bounds on any finite input"): on a few thousand hard states of
//! every kind (the generator of `examples/bound_fuzz.rs`, plus benchmark-like states),
//!
//! * the mean projection (all kinds) and the closed-form covariance projections (W2,
//!   W2-prec, Frobenius) return exactly the bits of a copy of that code kept here as the
//!   reference (two passes per safeguard step: write the interpolation, then re-evaluate the
//!   part with the crate's divergence functions), including every step field;
//! * a digest of all outputs and step fields of `DiagProjection` (KL included) matches the
//!   golden value recorded with that code. Values are hashed formatted with 12 significant
//!   digits, so a last-bit difference of another platform's `exp`/`ln` in the KL solver does
//!   not break it; the exact comparison is the reference check above.
//!
//! The states cover inactive, active, and active states whose first interpolation lands a
//! hair above the bound (so the safeguard shrinks the weight); the counts are asserted.

mod common;

use common::{log_uniform, normal};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trpl_core::diag::{SAFEGUARD_STEPS, project_cov_diag, project_mean_diag};
use trpl_core::{
    CovStep, DiagProjection, MeanStep, ProjectionConfig, ProjectionKind, cov_part_diag,
    mean_part_diag,
};

const ACTIVE_REL_TOL: f64 = trpl_core::diag::ACTIVE_REL_TOL;

/// Digest (FNV-1a, 64 bit) of every output and step field over the states below.
const GOLDEN: u64 = 0x4e7b_1e3d_04b2_a029;

// ---- reference: the safeguarded projections as of commit 26434c6 ----

fn ref_interpolate(x: &[f64], old: &[f64], k: f64, out: &mut [f64]) {
    if k == 0.0 {
        out.copy_from_slice(old);
        return;
    }
    for ((o, &m), &mo) in out.iter_mut().zip(x).zip(old) {
        *o = mo + k * (m - mo);
    }
}

/// Also returns the number of evaluations of `apply`.
fn ref_feasible_weight(eps: f64, k: f64, mut apply: impl FnMut(f64) -> f64) -> (f64, usize) {
    let mut k = k;
    let mut after = apply(k);
    let mut calls = 1;
    let mut j = 0;
    while after > eps || after.is_nan() {
        if j >= SAFEGUARD_STEPS || !after.is_finite() {
            apply(0.0);
            return (0.0, calls + 1);
        }
        k *= (eps / after).sqrt() * (1.0 - f64::EPSILON * 16f64.powi(j));
        after = apply(k);
        calls += 1;
        j += 1;
    }
    (k, calls)
}

fn ref_mean(
    kind: ProjectionKind,
    eps: f64,
    mean: &[f64],
    old_mean: &[f64],
    old_std: &[f64],
    out: &mut [f64],
) -> (MeanStep, usize) {
    let part = mean_part_diag(kind, mean, old_mean, old_std);
    if part <= eps * (1.0 + ACTIVE_REL_TOL) {
        out.copy_from_slice(mean);
        let step = MeanStep {
            part,
            scale: 1.0,
            active: false,
        };
        return (step, 0);
    }
    let (k, calls) = ref_feasible_weight(eps, (eps / part).sqrt(), |k| {
        ref_interpolate(mean, old_mean, k, out);
        mean_part_diag(kind, out, old_mean, old_std)
    });
    let step = MeanStep {
        part,
        scale: k,
        active: true,
    };
    (step, calls)
}

/// Closed-form kinds only.
fn ref_cov(
    kind: ProjectionKind,
    eps: f64,
    std: &[f64],
    old_std: &[f64],
    out: &mut [f64],
) -> (CovStep, usize) {
    assert_ne!(kind, ProjectionKind::Kl);
    let part = cov_part_diag(kind, std, old_std);
    if part <= eps * (1.0 + ACTIVE_REL_TOL) {
        out.copy_from_slice(std);
        let step = CovStep {
            part,
            active: false,
            eta: 0.0,
            t: 1.0,
            iterations: 0,
            converged: true,
        };
        return (step, 0);
    }
    let (k, calls) = ref_feasible_weight(eps, (eps / part).sqrt(), |k| {
        if kind == ProjectionKind::Frobenius && k != 0.0 {
            for ((o, &s), &so) in out.iter_mut().zip(std).zip(old_std) {
                let vo = so * so;
                *o = (vo + k * (s * s - vo)).sqrt();
            }
        } else {
            ref_interpolate(std, old_std, k, out);
        }
        cov_part_diag(kind, out, old_std)
    });
    let step = CovStep {
        part,
        active: true,
        eta: if k == 0.0 { f64::MAX } else { 1.0 / k - 1.0 },
        t: k,
        iterations: 0,
        converged: true,
    };
    (step, calls)
}

// ---- the hard states (as in examples/bound_fuzz.rs) ----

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

struct Batch {
    cfg: ProjectionConfig,
    d: usize,
    mean: Vec<f64>,
    std: Vec<f64>,
    old_mean: Vec<f64>,
    old_std: Vec<f64>,
}

const BATCH: usize = 32;

/// A hard batch (bound_fuzz's generator) for even `b`, a benchmark-like one (d = 15,
/// moderate changes, the bench's bounds) for odd `b`.
fn batch(r: &mut ChaCha8Rng, kind: ProjectionKind, b: usize) -> Batch {
    let n = BATCH;
    if b % 2 == 1 {
        let d = 15;
        let cfg = ProjectionConfig::new(kind, 0.005, 0.0005);
        let old_mean: Vec<f64> = (0..n * d).map(|_| r.random_range(-1.0..1.0)).collect();
        let old_std: Vec<f64> = (0..n * d).map(|_| r.random_range(0.5..1.5)).collect();
        let mean = old_mean
            .iter()
            .map(|m| m + r.random_range(-0.3..0.3))
            .collect();
        let std = old_std
            .iter()
            .map(|s| s * r.random_range(-0.5f64..0.5).exp())
            .collect();
        return Batch {
            cfg,
            d,
            mean,
            std,
            old_mean,
            old_std,
        };
    }
    let d = r.random_range(1..=64usize);
    let cfg = ProjectionConfig::new(kind, log_uniform(r, 1e-9, 1.0), log_uniform(r, 1e-9, 1.0));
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
            mean[i] = match mm {
                Mode::Same => old_mean[i],
                Mode::Tiny(e) => old_mean[i] + e * old_mean[i].abs().max(old_std[i]) * normal(r),
                Mode::Change(e) => old_mean[i] + e * old_std[i] * normal(r),
            };
            std[i] = match ms {
                Mode::Same => old_std[i],
                Mode::Tiny(e) => old_std[i] * (1.0 + e * normal(r)),
                Mode::Change(e) => old_std[i] * (e * normal(r)).exp(),
            }
            .clamp(1e-8, 1e8);
        }
    }
    Batch {
        cfg,
        d,
        mean,
        std,
        old_mean,
        old_std,
    }
}

// ---- digest ----

struct Fnv(u64);

impl Fnv {
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn f(&mut self, x: f64) {
        self.bytes(format!("{x:.11e};").as_bytes());
    }
    fn mean_step(&mut self, s: &MeanStep) {
        self.f(s.part);
        self.f(s.scale);
        self.bytes(&[u8::from(s.active)]);
    }
    fn cov_step(&mut self, s: &CovStep) {
        self.f(s.part);
        self.bytes(&[u8::from(s.active), u8::from(s.converged)]);
        self.f(s.eta);
        self.f(s.t);
        self.bytes(&s.iterations.to_le_bytes());
    }
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn same_mean_step(a: &MeanStep, b: &MeanStep) -> bool {
    a.part.to_bits() == b.part.to_bits()
        && a.scale.to_bits() == b.scale.to_bits()
        && a.active == b.active
}

fn same_cov_step(a: &CovStep, b: &CovStep) -> bool {
    a.part.to_bits() == b.part.to_bits()
        && a.eta.to_bits() == b.eta.to_bits()
        && a.t.to_bits() == b.t.to_bits()
        && a.active == b.active
        && a.iterations == b.iterations
        && a.converged == b.converged
}

/// Per kind and part: (inactive, active in one evaluation, active with a shrink).
#[derive(Default, Debug)]
struct Counts {
    inactive: usize,
    one_pass: usize,
    shrunk: usize,
}

impl Counts {
    fn add(&mut self, calls: usize) {
        match calls {
            0 => self.inactive += 1,
            1 => self.one_pass += 1,
            _ => self.shrunk += 1,
        }
    }
}

const BATCHES_PER_KIND: usize = 32;

#[test]
fn diag_projections_match_the_reference_bit_for_bit() {
    let mut r = ChaCha8Rng::seed_from_u64(0x5eed_d1a6);
    let mut digest = Fnv(0xcbf2_9ce4_8422_2325);
    let mut exact = Fnv(0xcbf2_9ce4_8422_2325);
    let mut states = 0;
    for kind in ProjectionKind::ALL {
        let (mut mc, mut cc) = (Counts::default(), Counts::default());
        for b in 0..BATCHES_PER_KIND {
            let x = batch(&mut r, kind, b);
            let (d, cfg) = (x.d, x.cfg);
            let p = DiagProjection::new(&cfg, d, &x.mean, &x.std, &x.old_mean, &x.old_std)
                .expect("valid input");
            for v in p.proj_mean().iter().chain(p.proj_std()) {
                digest.f(*v);
                exact.bytes(&v.to_bits().to_le_bytes());
            }
            for s in p.mean_steps() {
                digest.mean_step(s);
                exact.bytes(&s.part.to_bits().to_le_bytes());
                exact.bytes(&s.scale.to_bits().to_le_bytes());
            }
            for s in p.cov_steps() {
                digest.cov_step(s);
                exact.bytes(&s.eta.to_bits().to_le_bytes());
                exact.bytes(&s.t.to_bits().to_le_bytes());
            }
            let (mut out, mut want, mut scratch) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
            for s in 0..BATCH {
                states += 1;
                let sl = |v: &[f64]| v[s * d..(s + 1) * d].to_vec();
                let (m, sd, om, os) = (sl(&x.mean), sl(&x.std), sl(&x.old_mean), sl(&x.old_std));
                let got = project_mean_diag(kind, cfg.eps_mean, &m, &om, &os, &mut out);
                let (refs, calls) = ref_mean(kind, cfg.eps_mean, &m, &om, &os, &mut want);
                mc.add(calls);
                assert!(
                    same_bits(&out, &want) && same_mean_step(&got, &refs),
                    "{kind:?} mean, batch {b} state {s}: {got:?} vs {refs:?}"
                );
                assert!(same_bits(&out, &p.proj_mean()[s * d..(s + 1) * d]));
                let got = project_cov_diag(kind, cfg.eps_cov, &sd, &os, &mut scratch, &mut out);
                assert!(same_bits(&out, &p.proj_std()[s * d..(s + 1) * d]));
                assert!(same_cov_step(&got, &p.cov_steps()[s]));
                if kind != ProjectionKind::Kl {
                    let (refs, calls) = ref_cov(kind, cfg.eps_cov, &sd, &os, &mut want);
                    cc.add(calls);
                    assert!(
                        same_bits(&out, &want) && same_cov_step(&got, &refs),
                        "{kind:?} cov, batch {b} state {s}: {got:?} vs {refs:?}"
                    );
                }
            }
        }
        eprintln!("{kind:?}: mean {mc:?}, cov {cc:?}");
        // Every path is exercised, for every kind.
        assert!(
            mc.inactive >= 50 && mc.one_pass >= 50 && mc.shrunk >= 50,
            "{kind:?} {mc:?}"
        );
        if kind != ProjectionKind::Kl {
            assert!(
                cc.inactive >= 50 && cc.one_pass >= 50 && cc.shrunk >= 50,
                "{kind:?} {cc:?}"
            );
        }
    }
    eprintln!(
        "{states} states; digest {:#018x}, exact-bits digest {:#018x}",
        digest.0, exact.0
    );
    assert_eq!(
        digest.0, GOLDEN,
        "digest of the diagonal projections changed"
    );
}
