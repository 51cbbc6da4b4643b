//! The batch projection runs the diagonal mean and closed-form covariance projections four
//! states at a time with their divergence sums interleaved, and the rest of a chunk one by
//! one. This checks that the two paths agree bit for bit with the per-state functions
//! `project_mean_diag` / `project_cov_diag` (which `tests/diag_bit_identity.rs` pins to the
//! reference) on every batch shape that splits differently: batch sizes that are not
//! multiples of four, batches of several chunks, shared and broadcast reference rows, and
//! groups of four that mix inactive, one-pass, shrunk and old-value states. It also checks
//! that every part of the result meets its bound (`≤ ε` for projected parts), re-evaluated
//! with the crate's divergence functions.

mod common;

use common::{log_uniform, normal};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trpl_core::diag::{ACTIVE_REL_TOL, project_cov_diag, project_mean_diag};
use trpl_core::{DiagProjection, ProjectionConfig, ProjectionKind, cov_part_diag, mean_part_diag};

/// A row of the hard ranges: old stds log-uniform over [1e-8, 1e8], means at a scale of
/// 1e-8…1e8, and a new value equal to the old one, a tiny perturbation of it, or a change.
fn hard_row(r: &mut ChaCha8Rng, d: usize) -> [Vec<f64>; 4] {
    let (mut mean, mut std, mut old_mean, mut old_std) =
        (vec![0.0; d], vec![0.0; d], vec![0.0; d], vec![0.0; d]);
    let scale = log_uniform(r, 1e-8, 1e8);
    let (um, us): (f64, f64) = (r.random(), r.random());
    let (em, es) = (log_uniform(r, 1e-16, 3.0), log_uniform(r, 1e-16, 3.0));
    for i in 0..d {
        old_std[i] = log_uniform(r, 1e-8, 1e8);
        old_mean[i] = scale * normal(r);
        mean[i] = if um < 0.15 {
            old_mean[i]
        } else if em < 1e-4 {
            old_mean[i] + em * old_mean[i].abs().max(old_std[i]) * normal(r)
        } else {
            old_mean[i] + em * old_std[i] * normal(r)
        };
        std[i] = if us < 0.15 {
            old_std[i]
        } else if es < 1e-4 {
            old_std[i] * (1.0 + es * normal(r))
        } else {
            old_std[i] * (es * normal(r)).exp()
        }
        .clamp(1e-8, 1e8);
    }
    [mean, std, old_mean, old_std]
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// How the reference rows are shaped: per state, one shared row, or one `std` row
/// broadcast against per-state `old_std`.
#[derive(Debug, Clone, Copy)]
enum Shape {
    PerState,
    SharedOld,
    BroadcastStd,
}

#[derive(Debug, Default)]
struct Seen {
    inactive: usize,
    one_pass: usize,
    shrunk: usize,
    old: usize,
}

impl Seen {
    fn add(&mut self, active: bool, part: f64, eps: f64, k: f64) {
        if !active {
            self.inactive += 1;
        } else if k == 0.0 {
            self.old += 1;
        } else if k == (eps / part).sqrt() {
            self.one_pass += 1;
        } else {
            self.shrunk += 1;
        }
    }
}

#[test]
fn lanes_and_single_states_agree_bit_for_bit() {
    let mut r = ChaCha8Rng::seed_from_u64(0x001a_9e05);
    let sizes = [1usize, 3, 4, 5, 7, 8, 13, 63, 64, 65, 67, 130];
    for kind in ProjectionKind::ALL {
        let (mut mean_seen, mut cov_seen) = (Seen::default(), Seen::default());
        for (b, &n) in sizes.iter().cycle().take(3 * sizes.len()).enumerate() {
            let shape = [Shape::PerState, Shape::SharedOld, Shape::BroadcastStd][b % 3];
            let d = r.random_range(1..=64usize);
            // Bench-like bounds for a third of the batches, the hard range for the rest.
            let cfg = if b % 3 == 0 {
                ProjectionConfig::new(kind, 0.005, 0.0005)
            } else {
                ProjectionConfig::new(
                    kind,
                    log_uniform(&mut r, 1e-9, 1.0),
                    log_uniform(&mut r, 1e-9, 1.0),
                )
            };
            let rows: Vec<[Vec<f64>; 4]> = (0..n).map(|_| hard_row(&mut r, d)).collect();
            let cat = |j: usize, count: usize| -> Vec<f64> {
                rows[..count].iter().flat_map(|x| x[j].clone()).collect()
            };
            let (old_rows, std_rows) = match shape {
                Shape::PerState => (n, n),
                Shape::SharedOld => (1, n),
                Shape::BroadcastStd => (n, 1),
            };
            let (mean, std) = (cat(0, n), cat(1, std_rows));
            let (old_mean, old_std) = (cat(2, old_rows), cat(3, old_rows));
            let p = DiagProjection::new(&cfg, d, &mean, &std, &old_mean, &old_std).expect("valid");
            let row = |v: &[f64], rows: usize, i: usize| -> Vec<f64> {
                let j = if rows == 1 { 0 } else { i };
                v[j * d..(j + 1) * d].to_vec()
            };
            let mut out = vec![0.0; d];
            let mut scratch = vec![0.0; d];
            for i in 0..n {
                let (om, os) = (row(&old_mean, old_rows, i), row(&old_std, old_rows, i));
                let m = row(&mean, n, i);
                let step = project_mean_diag(kind, cfg.eps_mean, &m, &om, &os, &mut out);
                let got = &p.proj_mean()[i * d..(i + 1) * d];
                assert!(
                    same_bits(got, &out) && step == p.mean_steps()[i],
                    "{kind:?} mean, n = {n}, {shape:?}, state {i}"
                );
                mean_seen.add(step.active, step.part, cfg.eps_mean, step.scale);
                let after = mean_part_diag(kind, got, &om, &os);
                let bound = if step.active {
                    cfg.eps_mean
                } else {
                    cfg.eps_mean * (1.0 + ACTIVE_REL_TOL)
                };
                assert!(after <= bound, "{kind:?} mean part {after} > {bound}");
            }
            for i in 0..p.cov_rows() {
                let os = row(&old_std, old_rows, i);
                let s = row(&std, std_rows, i);
                let step = project_cov_diag(kind, cfg.eps_cov, &s, &os, &mut scratch, &mut out);
                let got = &p.proj_std()[i * d..(i + 1) * d];
                assert!(
                    same_bits(got, &out) && step == p.cov_steps()[i],
                    "{kind:?} cov, n = {n}, {shape:?}, row {i}"
                );
                cov_seen.add(step.active, step.part, cfg.eps_cov, step.t);
                let after = cov_part_diag(kind, got, &os);
                let bound = if step.active {
                    cfg.eps_cov
                } else {
                    cfg.eps_cov * (1.0 + ACTIVE_REL_TOL)
                };
                assert!(after <= bound, "{kind:?} cov part {after} > {bound}");
            }
        }
        eprintln!("{kind:?}: mean {mean_seen:?}, cov {cov_seen:?}");
        assert!(
            mean_seen.inactive >= 20 && mean_seen.one_pass >= 20 && mean_seen.shrunk >= 20,
            "{kind:?} mean {mean_seen:?}"
        );
        if kind != ProjectionKind::Kl {
            assert!(
                cov_seen.inactive >= 20 && cov_seen.one_pass >= 20 && cov_seen.shrunk >= 20,
                "{kind:?} cov {cov_seen:?}"
            );
        }
    }
}
