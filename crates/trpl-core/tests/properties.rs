//! Properties over random inputs (proptest, deterministic seed): the bounds hold after
//! projection, inputs inside the trust region come back bit-identical, projecting twice
//! changes nothing, the diagonal and full code agree on diagonal inputs, and in 1-D every
//! projection reduces to its closed form.

mod common;

use common::{diag_chols, max_abs_diff};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use trpl_core::diag::ACTIVE_REL_TOL;
use trpl_core::divergence::FullScratch;
use trpl_core::full::CovGrad;
use trpl_core::kl_solver::KL_REL_TOL;
use trpl_core::{
    DiagProjection, FullProjection, ProjectionConfig, ProjectionKind, cov_part_diag, cov_part_full,
    mean_part_diag, mean_part_full,
};

/// Relative accuracy of an active bound after projection: the 1e-8 for the KL
/// covariance part (solver stops at `KL_REL_TOL` = 1e-12; re-evaluating the divergence from
/// the rounded output adds a little); the closed forms are far more accurate.
const BOUND_TOL: f64 = 1e-8;
/// Agreement of the diagonal and full code paths on diagonal inputs.
const AGREE_TOL: f64 = 1e-10;

fn config(seed: u64) -> Config {
    Config {
        cases: 256,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

fn kind() -> impl Strategy<Value = ProjectionKind> {
    prop_oneof![
        Just(ProjectionKind::Kl),
        Just(ProjectionKind::W2),
        Just(ProjectionKind::W2Prec),
        Just(ProjectionKind::Frobenius),
    ]
}

/// Log-uniform bound in [1e-9, 1].
fn bound() -> impl Strategy<Value = f64> {
    (-9.0f64..0.0).prop_map(|e| 10f64.powf(e))
}

fn std_value() -> impl Strategy<Value = f64> {
    (-1.5f64..1.5).prop_map(f64::exp)
}

/// A batch of diagonal Gaussians and references: (d, n, mean, std, old_mean, old_std).
#[derive(Debug, Clone)]
struct DiagBatch {
    d: usize,
    mean: Vec<f64>,
    std: Vec<f64>,
    old_mean: Vec<f64>,
    old_std: Vec<f64>,
}

fn diag_batch(max_d: usize) -> impl Strategy<Value = DiagBatch> {
    (1usize..=max_d, 1usize..=4).prop_flat_map(|(d, n)| {
        (
            prop::collection::vec(-2.0f64..2.0, n * d),
            prop::collection::vec(std_value(), n * d),
            prop::collection::vec(-2.0f64..2.0, n * d),
            prop::collection::vec(std_value(), n * d),
        )
            .prop_map(move |(mean, std, old_mean, old_std)| DiagBatch {
                d,
                mean,
                std,
                old_mean,
                old_std,
            })
    })
}

/// Random SPD covariances as Cholesky factors: positive diagonal, bounded off-diagonal.
fn chol_batch(n: usize, d: usize) -> impl Strategy<Value = Vec<f64>> {
    (
        prop::collection::vec(std_value(), n * d),
        prop::collection::vec(-0.5f64..0.5, n * d * d),
    )
        .prop_map(move |(diag, off)| {
            let mut l = vec![0.0; n * d * d];
            for s in 0..n {
                for i in 0..d {
                    for j in 0..i {
                        l[s * d * d + i * d + j] = off[s * d * d + i * d + j];
                    }
                    l[s * d * d + i * d + i] = diag[s * d + i];
                }
            }
            l
        })
}

#[derive(Debug, Clone)]
struct FullBatch {
    d: usize,
    mean: Vec<f64>,
    chol: Vec<f64>,
    old_mean: Vec<f64>,
    old_chol: Vec<f64>,
}

fn full_batch(max_d: usize) -> impl Strategy<Value = FullBatch> {
    (1usize..=max_d, 1usize..=3).prop_flat_map(|(d, n)| {
        (
            prop::collection::vec(-2.0f64..2.0, n * d),
            chol_batch(n, d),
            prop::collection::vec(-2.0f64..2.0, n * d),
            chol_batch(n, d),
        )
            .prop_map(move |(mean, chol, old_mean, old_chol)| FullBatch {
                d,
                mean,
                chol,
                old_mean,
                old_chol,
            })
    })
}

fn check_bound(part: f64, eps: f64, active: bool, what: &str) -> Result<(), TestCaseError> {
    prop_assert!(
        part <= eps * (1.0 + BOUND_TOL),
        "{what}: part {part:e} exceeds bound {eps:e}"
    );
    if active {
        prop_assert!(
            (part / eps - 1.0).abs() <= BOUND_TOL,
            "{what}: active part {part:e} is not at the bound {eps:e}"
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(1))]

    #[test]
    fn bounds_hold_after_diagonal_projection(b in diag_batch(12), kind in kind(), em in bound(), ec in bound()) {
        let cfg = ProjectionConfig::new(kind, em, ec);
        let p = DiagProjection::new(&cfg, b.d, &b.mean, &b.std, &b.old_mean, &b.old_std).expect("valid");
        let d = b.d;
        for s in 0..p.n() {
            let sl = s * d..(s + 1) * d;
            let m = mean_part_diag(kind, &p.proj_mean()[sl.clone()], &b.old_mean[sl.clone()], &b.old_std[sl.clone()]);
            check_bound(m, em, p.mean_steps()[s].active, &format!("{kind:?} mean"))?;
            let c = cov_part_diag(kind, &p.proj_std()[sl.clone()], &b.old_std[sl]);
            let st = p.cov_steps()[s];
            prop_assert!(st.converged);
            check_bound(c, ec, st.active, &format!("{kind:?} cov (η = {:e})", st.eta))?;
        }
    }

    #[test]
    fn bounds_hold_after_full_projection(b in full_batch(7), kind in kind(), em in bound(), ec in bound()) {
        let cfg = ProjectionConfig::new(kind, em, ec);
        let p = FullProjection::new(&cfg, b.d, &b.mean, &b.chol, &b.old_mean, &b.old_chol).expect("valid");
        let (d, dd) = (b.d, b.d * b.d);
        let mut scratch = FullScratch::new(d);
        for s in 0..p.n() {
            let m = mean_part_full(kind, &p.proj_mean()[s * d..(s + 1) * d], &b.old_mean[s * d..(s + 1) * d], &b.old_chol[s * dd..(s + 1) * dd], &mut scratch);
            check_bound(m, em, p.mean_steps()[s].active, &format!("{kind:?} mean"))?;
            let c = cov_part_full(kind, &p.proj_chol()[s * dd..(s + 1) * dd], &b.old_chol[s * dd..(s + 1) * dd], &mut scratch);
            let st = p.cov_steps()[s];
            prop_assert!(st.converged);
            check_bound(c, ec, st.active, &format!("{kind:?} cov (η = {:e})", st.eta))?;
        }
    }

    #[test]
    fn inputs_inside_the_trust_region_are_untouched(b in diag_batch(10), f in full_batch(6), kind in kind()) {
        // Bounds above every part: nothing may change, not even in the last bit, and
        // gradients pass straight through.
        let d = b.d;
        let mut em: f64 = 1e-300;
        let mut ec: f64 = 1e-300;
        for s in 0..b.mean.len() / d {
            let sl = s * d..(s + 1) * d;
            em = em.max(mean_part_diag(kind, &b.mean[sl.clone()], &b.old_mean[sl.clone()], &b.old_std[sl.clone()]));
            ec = ec.max(cov_part_diag(kind, &b.std[sl.clone()], &b.old_std[sl]));
        }
        let cfg = ProjectionConfig::new(kind, em, ec);
        let p = DiagProjection::new(&cfg, d, &b.mean, &b.std, &b.old_mean, &b.old_std).expect("valid");
        prop_assert_eq!(p.proj_mean(), &b.mean[..]);
        prop_assert_eq!(p.proj_std(), &b.std[..]);
        let g: Vec<f64> = (0..b.mean.len()).map(|i| (i as f64 * 0.7).sin()).collect();
        prop_assert_eq!(p.backward_mean(&g).expect("shape"), g.clone());
        prop_assert_eq!(p.backward_std(&g).expect("shape"), g);

        let (d, dd) = (f.d, f.d * f.d);
        let mut scratch = FullScratch::new(d);
        let mut em: f64 = 1e-300;
        let mut ec: f64 = 1e-300;
        for s in 0..f.mean.len() / d {
            em = em.max(mean_part_full(kind, &f.mean[s * d..(s + 1) * d], &f.old_mean[s * d..(s + 1) * d], &f.old_chol[s * dd..(s + 1) * dd], &mut scratch));
            ec = ec.max(cov_part_full(kind, &f.chol[s * dd..(s + 1) * dd], &f.old_chol[s * dd..(s + 1) * dd], &mut scratch));
        }
        let cfg = ProjectionConfig::new(kind, em, ec);
        let p = FullProjection::new(&cfg, d, &f.mean, &f.chol, &f.old_mean, &f.old_chol).expect("valid");
        prop_assert_eq!(p.proj_mean(), &f.mean[..]);
        prop_assert_eq!(p.proj_chol(), &f.chol[..]);
    }

    #[test]
    fn projecting_a_projected_input_changes_nothing(b in diag_batch(10), f in full_batch(6), kind in kind(), em in bound(), ec in bound()) {
        let cfg = ProjectionConfig::new(kind, em, ec);
        let p1 = DiagProjection::new(&cfg, b.d, &b.mean, &b.std, &b.old_mean, &b.old_std).expect("valid");
        let p2 = DiagProjection::new(&cfg, b.d, p1.proj_mean(), p1.proj_std(), &b.old_mean, &b.old_std).expect("valid");
        prop_assert_eq!(p2.proj_mean(), p1.proj_mean());
        prop_assert_eq!(p2.proj_std(), p1.proj_std());
        let q1 = FullProjection::new(&cfg, f.d, &f.mean, &f.chol, &f.old_mean, &f.old_chol).expect("valid");
        let q2 = FullProjection::new(&cfg, f.d, q1.proj_mean(), q1.proj_chol(), &f.old_mean, &f.old_chol).expect("valid");
        prop_assert_eq!(q2.proj_mean(), q1.proj_mean());
        prop_assert_eq!(q2.proj_chol(), q1.proj_chol());
    }

    #[test]
    fn diagonal_and_full_code_agree_on_diagonal_inputs(b in diag_batch(10), kind in kind(), em in bound(), ec in bound()) {
        let d = b.d;
        let cfg = ProjectionConfig::new(kind, em, ec);
        let p = DiagProjection::new(&cfg, d, &b.mean, &b.std, &b.old_mean, &b.old_std).expect("valid");
        let q = FullProjection::new(&cfg, d, &b.mean, &diag_chols(&b.std, d), &b.old_mean, &diag_chols(&b.old_std, d)).expect("valid");
        prop_assert!(max_abs_diff(p.proj_mean(), q.proj_mean()) <= AGREE_TOL);
        prop_assert!(max_abs_diff(&diag_chols(p.proj_std(), d), q.proj_chol()) <= AGREE_TOL,
            "{kind:?}: diag {:?} vs full {:?}", p.proj_std(), q.proj_chol());
        let g: Vec<f64> = (0..b.mean.len()).map(|i| (i as f64 * 1.3).cos()).collect();
        prop_assert!(max_abs_diff(&p.backward_mean(&g).expect("shape"), &q.backward_mean(&g).expect("shape")) <= AGREE_TOL);
        let g_std = p.backward_std(&g).expect("shape");
        let g_chol = q.backward_cov(CovGrad::Chol(&diag_chols(&g, d))).expect("shape");
        let scale = g_std.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        prop_assert!(max_abs_diff(&diag_chols(&g_std, d), &g_chol) <= AGREE_TOL * scale,
            "{kind:?}: diag grad {:?} vs full {:?}", g_std, g_chol);
    }

    #[test]
    fn one_dimensional_projections_have_closed_forms(
        m in -2.0f64..2.0, s in std_value(), mo in -2.0f64..2.0, so in std_value(),
        kind in kind(), em in bound(), ec in bound(),
    ) {
        let cfg = ProjectionConfig::new(kind, em, ec);
        let p = DiagProjection::new(&cfg, 1, &[m], &[s], &[mo], &[so]).expect("valid");
        let (pm, ps) = (p.proj_mean()[0], p.proj_std()[0]);
        let delta = m - mo;
        // Mean: the boundary point on the segment towards μ_o.
        let radius = match kind {
            ProjectionKind::Kl => so * (2.0 * em).sqrt(),
            ProjectionKind::W2Prec => so * em.sqrt(),
            ProjectionKind::W2 | ProjectionKind::Frobenius => em.sqrt(),
        };
        let expected_mean = if delta.abs() <= radius * (1.0 + 1e-9) { m } else { mo + delta.signum() * radius };
        prop_assert!((pm - expected_mean).abs() <= 1e-12 * (1.0 + pm.abs()), "{kind:?} mean {pm} vs {expected_mean}");
        // Covariance.
        let part = cov_part_diag(kind, &[s], &[so]);
        if part <= ec * (1.0 + 1e-9) {
            prop_assert_eq!(ps, s);
        } else {
            let up = s > so;
            let sign = if up { 1.0 } else { -1.0 };
            let expected = match kind {
                ProjectionKind::W2 => so + sign * ec.sqrt(),
                ProjectionKind::W2Prec => so * (1.0 + sign * ec.sqrt()),
                ProjectionKind::Frobenius => (so * so + sign * ec.sqrt()).sqrt(),
                // ½ (r − 1 − ln r) = ε_Σ with r = σ̃²/σ_o² on the side of σ, by bisection.
                ProjectionKind::Kl => {
                    let f = |r: f64| 0.5 * (r - 1.0 - r.ln()) - ec;
                    let (mut lo, mut hi) = if up { (1.0, (s / so).powi(2)) } else { ((s / so).powi(2), 1.0) };
                    for _ in 0..200 {
                        let mid = 0.5 * (lo + hi);
                        if (f(mid) > 0.0) == up { hi = mid } else { lo = mid }
                    }
                    so * (0.5 * (lo + hi)).sqrt()
                }
            };
            // The KL root is ill-conditioned in r near r = 1 (f′(1) = 0), so compare the
            // constraint residual there rather than σ̃ itself.
            if kind == ProjectionKind::Kl {
                let after = cov_part_diag(kind, &[ps], &[so]);
                prop_assert!((after / ec - 1.0).abs() <= 1e3 * KL_REL_TOL, "KL part {after:e} vs {ec:e}");
                prop_assert!((ps > so) == up);
                prop_assert!((ps - expected).abs() <= 1e-6 * expected, "KL std {ps} vs {expected}");
            } else {
                prop_assert!((ps - expected).abs() <= 1e-12 * expected, "{kind:?} std {ps} vs {expected}");
            }
        }
    }

    #[test]
    fn reprojecting_into_a_used_value_equals_a_fresh_projection(a in diag_batch(8), b in diag_batch(8), kind in kind(), em in bound(), ec in bound()) {
        // A value that held another batch (of another shape) must give bit-identical
        // results to a fresh projection, gradients included.
        let cfg = ProjectionConfig::new(kind, em, ec);
        let mut reused = DiagProjection::new(&cfg, a.d, &a.mean, &a.std, &a.old_mean, &a.old_std).expect("valid");
        reused.reproject(&cfg, b.d, &b.mean, &b.std, &b.old_mean, &b.old_std).expect("valid");
        let fresh = DiagProjection::new(&cfg, b.d, &b.mean, &b.std, &b.old_mean, &b.old_std).expect("valid");
        prop_assert_eq!(reused.proj_mean(), fresh.proj_mean());
        prop_assert_eq!(reused.proj_std(), fresh.proj_std());
        let g: Vec<f64> = (0..b.mean.len()).map(|i| (i as f64 * 0.3).sin()).collect();
        let mut gm = vec![1.0; 3];
        let mut gs = vec![];
        reused.backward_mean_into(&g, &mut gm).expect("shape");
        reused.backward_std_into(&g, &mut gs).expect("shape");
        prop_assert_eq!(gm, fresh.backward_mean(&g).expect("shape"));
        prop_assert_eq!(gs, fresh.backward_std(&g).expect("shape"));
    }
}

/// A state of the hard-input ranges: how the new Gaussian relates to the old one.
/// `sel` < 1 (a tenth): identical; < 3: a tiny relative perturbation `10^(−16…−4)`;
/// otherwise a change of relative size `10^(−3…0.5)`. `frac` ∈ [0, 1) picks the size.
fn relative_change(sel: u8, frac: f64) -> Option<f64> {
    match sel {
        0 => None,
        1 | 2 => Some(10f64.powf(-16.0 + 12.0 * frac)),
        _ => Some(10f64.powf(-3.0 + 3.5 * frac)),
    }
}

/// Diagonal batches of the hard ranges (`tests` of issue 23): dimension 1–64, old stds
/// log-uniform over [1e-8, 1e8] per component, means at scales 1e-8…1e8, new Gaussians
/// identical, tiny perturbations or changes (see [`relative_change`]), every std in
/// [1e-8, 1e8]. Up to 9 states, so that the batch projection's interleaved groups of four
/// states (and a remainder run one by one) are exercised, not only single states.
fn hard_diag_batch() -> impl Strategy<Value = DiagBatch> {
    (1usize..=64, 1usize..=9).prop_flat_map(|(d, n)| {
        (
            prop::collection::vec(-8.0f64..8.0, n * d),
            prop::collection::vec(-8.0f64..8.0, n),
            prop::collection::vec((0u8..10, 0.0f64..1.0, 0u8..10, 0.0f64..1.0), n),
            prop::collection::vec(-1.0f64..1.0, 3 * n * d),
        )
            .prop_map(move |(log_std, log_scale, modes, dir)| {
                let mut b = DiagBatch {
                    d,
                    mean: vec![0.0; n * d],
                    std: vec![0.0; n * d],
                    old_mean: vec![0.0; n * d],
                    old_std: vec![0.0; n * d],
                };
                for s in 0..n {
                    let (ms, mf, ss, sf) = modes[s];
                    for i in s * d..(s + 1) * d {
                        let so = 10f64.powf(log_std[i]);
                        let mo = 10f64.powf(log_scale[s]) * dir[3 * i];
                        b.old_std[i] = so;
                        b.old_mean[i] = mo;
                        b.mean[i] = match relative_change(ms, mf) {
                            None => mo,
                            Some(e) if ms < 3 => mo + e * mo.abs().max(so) * dir[3 * i + 1],
                            Some(e) => mo + e * so * 3.0 * dir[3 * i + 1],
                        };
                        b.std[i] = match relative_change(ss, sf) {
                            None => so,
                            Some(e) if ss < 3 => so * (1.0 + e * dir[3 * i + 2]),
                            Some(e) => so * (3.0 * e * dir[3 * i + 2]).exp(),
                        }
                        .clamp(1e-8, 1e8);
                    }
                }
                b
            })
    })
}

/// One full-covariance state of the hard ranges: `L_o` with a scale log-uniform over
/// [1e-7, 1e7] and a spread of 10² between directions, `L = L_o M` with `M` lower triangular
/// (identity, a tiny perturbation or a change), dimension 1–64.
fn hard_full_state() -> impl Strategy<Value = FullBatch> {
    (1usize..=64).prop_flat_map(|d| {
        (
            -7.0f64..7.0,
            -8.0f64..8.0,
            (0u8..10, 0.0f64..1.0, 0u8..10, 0.0f64..1.0),
            prop::collection::vec(-1.0f64..1.0, 2 * d * d + 2 * d),
        )
            .prop_map(move |(log_scale, log_mean, (ms, mf, cs, cf), r)| {
                let dd = d * d;
                let scale = 10f64.powf(log_scale);
                let mut old_chol = vec![0.0; dd];
                let mut m = vec![0.0; dd];
                let change = relative_change(cs, cf);
                for i in 0..d {
                    let di = scale * 10f64.powf(r[i * d + i]);
                    old_chol[i * d + i] = di;
                    for j in 0..i {
                        old_chol[i * d + j] = 0.5 * di * r[i * d + j] / (d as f64).sqrt();
                    }
                    for j in 0..=i {
                        let x = r[dd + i * d + j];
                        m[i * d + j] = match change {
                            None => f64::from(u8::from(i == j)),
                            Some(e) if cs < 3 => f64::from(u8::from(i == j)) + e * x,
                            Some(e) if i == j => (3.0 * e * x).exp(),
                            Some(e) => e * x / (d as f64).sqrt(),
                        };
                    }
                }
                let mut chol = vec![0.0; dd];
                for i in 0..d {
                    for j in 0..=i {
                        chol[i * d + j] = (j..=i).map(|k| old_chol[i * d + k] * m[k * d + j]).sum();
                    }
                }
                let mo: Vec<f64> = (0..d)
                    .map(|i| 10f64.powf(log_mean) * r[2 * dd + i])
                    .collect();
                let mean = (0..d)
                    .map(|i| match relative_change(ms, mf) {
                        None => mo[i],
                        Some(e) if ms < 3 => mo[i] + e * mo[i].abs().max(scale) * r[2 * dd + d + i],
                        Some(e) => mo[i] + e * scale * 3.0 * r[2 * dd + d + i],
                    })
                    .collect();
                FullBatch {
                    d,
                    mean,
                    chol,
                    old_mean: mo,
                    old_chol,
                }
            })
    })
}

/// Every part after projection, re-evaluated from the returned values, is within the
/// bound up to the activity slack `ACTIVE_REL_TOL` (inactive inputs pass unchanged and may
/// sit up to 1e-9 above it); active parts are pulled to at most the bound itself.
fn check_hard_bound(part: f64, eps: f64, active: bool, what: &str) -> Result<(), TestCaseError> {
    let tol = if active {
        HARD_ACTIVE_TOL
    } else {
        ACTIVE_REL_TOL
    };
    prop_assert!(part.is_finite(), "{what}: part {part}");
    prop_assert!(
        part <= eps * (1.0 + tol),
        "{what}: part {part:e} exceeds bound {eps:e} by {:e} relative",
        part / eps - 1.0
    );
    Ok(())
}

/// Active parts of the hard-input test: the safeguard re-evaluates every projected part
/// except the W2 covariance parts of full factors, whose re-evaluation is skipped when the
/// a-priori rounding estimate is below 1e-10 of the part.
const HARD_ACTIVE_TOL: f64 = 1e-10;

proptest! {
    #![proptest_config(Config { cases: 48, ..config(23) })]

    #[test]
    fn bounds_hold_on_hard_inputs(b in hard_diag_batch(), f in hard_full_state(), kind in kind(), em in bound(), ec in bound()) {
        let cfg = ProjectionConfig::new(kind, em, ec);
        let p = DiagProjection::new(&cfg, b.d, &b.mean, &b.std, &b.old_mean, &b.old_std).expect("valid");
        let d = b.d;
        for s in 0..p.n() {
            let sl = s * d..(s + 1) * d;
            let m = mean_part_diag(kind, &p.proj_mean()[sl.clone()], &b.old_mean[sl.clone()], &b.old_std[sl.clone()]);
            check_hard_bound(m, em, p.mean_steps()[s].active, &format!("{kind:?} diag mean, d = {d}"))?;
            let c = cov_part_diag(kind, &p.proj_std()[sl.clone()], &b.old_std[sl]);
            check_hard_bound(c, ec, p.cov_steps()[s].active, &format!("{kind:?} diag cov, d = {d}"))?;
        }
        let (d, dd) = (f.d, f.d * f.d);
        let q = FullProjection::new(&cfg, d, &f.mean, &f.chol, &f.old_mean, &f.old_chol).expect("valid");
        let mut scratch = FullScratch::new(d);
        let m = mean_part_full(kind, q.proj_mean(), &f.old_mean, &f.old_chol, &mut scratch);
        check_hard_bound(m, em, q.mean_steps()[0].active, &format!("{kind:?} full mean, d = {d}"))?;
        let c = cov_part_full(kind, &q.proj_chol()[..dd], &f.old_chol, &mut scratch);
        check_hard_bound(c, ec, q.cov_steps()[0].active, &format!("{kind:?} full cov, d = {d}"))?;
    }
}
