//! Trajectory distributions: Monte-Carlo agreement of mean and covariance, the
//! log-likelihood against an independent dense computation, and the error cases.

mod common;

use common::{build, random_params, rng, uniform};
use movprim::{DmpConfig, MovementPrimitive, MpCommon, MpError, ProDmpConfig, ProMpConfig};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Largest z-score of a Monte-Carlo estimate tolerated over all entries (a few hundred to
/// a few thousand nearly Gaussian statistics; the seed is fixed).
const MAX_Z: f64 = 5.0;
const SAMPLES: usize = 20_000;

/// A random SPD covariance L Lᵀ + εI of size n, and its Cholesky factor L (row-major).
fn random_spd(r: &mut ChaCha8Rng, n: usize, scale: f64) -> (Vec<f64>, Vec<f64>) {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            l[i * n + j] = scale * uniform(r, 1, -1.0, 1.0)[0];
        }
        l[i * n + i] = scale * (0.5 + uniform(r, 1, 0.0, 1.0)[0]);
    }
    let mut cov = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            cov[i * n + j] = (0..n).map(|k| l[i * n + k] * l[j * n + k]).sum();
        }
    }
    (cov, l)
}

/// Samples trajectories with weights θ = μ + L ξ and checks the sample mean and
/// covariance of positions and velocities against the analytic distribution.
fn check_monte_carlo(mp: &MovementPrimitive, seed: u64) {
    let mut r = rng(seed);
    let d = mp.num_dof();
    let nph = mp.num_phase_params();
    let nw = d * mp.weights_per_dof();
    let np = mp.num_params();
    let mut mean = random_params(mp, &mut r, 1.0);
    if mp.learns_delay() {
        // A start with velocity must not wait for a delay.
        mean[usize::from(mp.learns_tau())] = 0.0;
    }
    let (cov, l) = random_spd(&mut r, nw, 0.3);
    let y0 = uniform(&mut r, d, -1.0, 1.0);
    let v0 = uniform(&mut r, d, -0.5, 0.5);
    let times = mp.default_times().to_vec();
    let dist = mp
        .trajectory_distribution(&mean, &cov, 0.0, &y0, &v0, &times)
        .expect("valid inputs");
    let mut params = vec![0.0; SAMPLES * np];
    for s in 0..SAMPLES {
        let xi: Vec<f64> = (0..nw).map(|_| StandardNormal.sample(&mut r)).collect();
        let p = &mut params[s * np..(s + 1) * np];
        p[..nph].copy_from_slice(&mean[..nph]);
        for i in 0..nw {
            p[nph + i] = mean[nph + i] + (0..=i).map(|k| l[i * nw + k] * xi[k]).sum::<f64>();
        }
    }
    let n = times.len() * d;
    let (mut pos, mut vel) = (vec![0.0; SAMPLES * n], vec![0.0; SAMPLES * n]);
    let y0s: Vec<f64> = (0..SAMPLES).flat_map(|_| y0.iter().copied()).collect();
    let v0s: Vec<f64> = (0..SAMPLES).flat_map(|_| v0.iter().copied()).collect();
    mp.trajectories_into(&params, 0.0, &y0s, &v0s, &times, &mut pos, &mut vel)
        .expect("valid batch");
    for (name, samples, m, c) in [
        ("pos", &pos, dist.pos_mean(), dist.pos_cov()),
        ("vel", &vel, dist.vel_mean(), dist.vel_cov()),
    ] {
        let mut sm = vec![0.0; n];
        for s in 0..SAMPLES {
            for i in 0..n {
                sm[i] += samples[s * n + i] / SAMPLES as f64;
            }
        }
        let mut sc = vec![0.0; n * n];
        for s in 0..SAMPLES {
            let x = &samples[s * n..(s + 1) * n];
            for i in 0..n {
                for j in 0..n {
                    sc[i * n + j] += (x[i] - sm[i]) * (x[j] - sm[j]) / (SAMPLES - 1) as f64;
                }
            }
        }
        let (mut zm, mut zc): (f64, f64) = (0.0, 0.0);
        for i in 0..n {
            let var = c[i * n + i];
            if var > 1e-14 {
                zm = zm.max((sm[i] - m[i]).abs() / (var / SAMPLES as f64).sqrt());
            } else {
                assert!(
                    (sm[i] - m[i]).abs() < 1e-9,
                    "{name}: deterministic entry {i} off"
                );
            }
            for j in 0..n {
                let se =
                    ((c[i * n + i] * c[j * n + j] + c[i * n + j].powi(2)) / SAMPLES as f64).sqrt();
                let diff = (sc[i * n + j] - c[i * n + j]).abs();
                if se > 1e-14 {
                    zc = zc.max(diff / se);
                } else {
                    assert!(
                        diff < 1e-9,
                        "{name}: deterministic covariance ({i}, {j}) off by {diff}"
                    );
                }
            }
        }
        assert!(
            zm < MAX_Z && zc < MAX_Z,
            "{name}: largest z-scores mean {zm}, covariance {zc}"
        );
    }
}

/// The ProMP trajectory covariance matches a Monte-Carlo estimate from sampled weights.
#[test]
fn promp_covariance_matches_monte_carlo() {
    let mp = build(ProMpConfig {
        common: MpCommon {
            num_dof: 2,
            num_basis: 4,
            duration: 1.0,
            dt: 0.1,
            ..MpCommon::promp()
        },
    });
    check_monte_carlo(&mp, 31);
}

/// Same for a ProDMP (weights and goals random, initial state fixed), with learned τ
/// and delay held at the mean's values.
#[test]
fn prodmp_covariance_matches_monte_carlo() {
    let mp = build(ProDmpConfig {
        common: MpCommon {
            num_dof: 2,
            num_basis: 3,
            duration: 1.0,
            dt: 0.1,
            learn_tau: true,
            learn_delay: true,
            ..MpCommon::prodmp()
        },
        ..Default::default()
    });
    check_monte_carlo(&mp, 32);
}

/// Solves A x = b and returns (x, ln det A) by Gauss–Jordan elimination with partial
/// pivoting: an independent dense reference for the Cholesky-based log-likelihood.
fn gauss_solve(mut a: Vec<f64>, mut b: Vec<f64>, n: usize) -> (Vec<f64>, f64) {
    let mut log_det = 0.0;
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&i, &j| a[i * n + col].abs().total_cmp(&a[j * n + col].abs()))
            .expect("non-empty");
        if piv != col {
            for k in 0..n {
                a.swap(col * n + k, piv * n + k);
            }
            b.swap(col, piv);
        }
        let p = a[col * n + col];
        log_det += p.abs().ln();
        for row in 0..n {
            if row != col {
                let f = a[row * n + col] / p;
                for k in 0..n {
                    a[row * n + k] -= f * a[col * n + k];
                }
                b[row] -= f * b[col];
            }
        }
    }
    let x = (0..n).map(|i| b[i] / a[i * n + i]).collect();
    (x, log_det)
}

/// The log-likelihood equals −½(rᵀC⁻¹r + ln det C + n ln 2π) computed densely.
#[test]
fn log_likelihood_matches_dense_formula() {
    let mut r = rng(33);
    let mp = build(ProMpConfig {
        common: MpCommon {
            num_dof: 2,
            num_basis: 3,
            duration: 0.5,
            dt: 0.1,
            ..MpCommon::promp()
        },
    });
    let nw = mp.num_params();
    let mean = random_params(&mp, &mut r, 1.0);
    let (cov, _) = random_spd(&mut r, nw, 0.5);
    let y0 = [0.2, -0.1];
    let times = mp.default_times().to_vec();
    let dist = mp
        .trajectory_distribution(&mean, &cov, 0.0, &y0, &[0.0; 2], &times)
        .expect("valid");
    let n = times.len() * 2;
    let noise = 1e-3;
    let obs: Vec<f64> = dist
        .pos_mean()
        .iter()
        .map(|m| m + uniform(&mut r, 1, -0.1, 0.1)[0])
        .collect();
    let ll = dist.log_likelihood(&obs, noise).expect("positive definite");
    let mut c = dist.pos_cov().to_vec();
    for i in 0..n {
        c[i * n + i] += noise;
    }
    let res: Vec<f64> = obs
        .iter()
        .zip(dist.pos_mean())
        .map(|(o, m)| o - m)
        .collect();
    let (x, log_det) = gauss_solve(c, res.clone(), n);
    let quad: f64 = res.iter().zip(&x).map(|(a, b)| a * b).sum();
    let expected = -0.5 * (quad + log_det + n as f64 * (2.0 * std::f64::consts::PI).ln());
    let err = (ll - expected).abs();
    assert!(
        err < 1e-8 * expected.abs().max(1.0),
        "log-likelihood {ll} vs dense {expected}"
    );
    // The mean itself is more likely than a shifted trajectory.
    let shifted: Vec<f64> = dist.pos_mean().iter().map(|m| m + 0.05).collect();
    assert!(
        dist.log_likelihood(dist.pos_mean(), noise).unwrap()
            > dist.log_likelihood(&shifted, noise).unwrap()
    );
    let std = dist.pos_std();
    assert!((std[3] - dist.pos_cov()[3 * n + 3].sqrt()).abs() < 1e-15);
}

/// Error cases: DMPs have no closed-form distribution, covariance sizes are checked, a
/// singular covariance without observation noise is not positive definite.
#[test]
fn distribution_errors() {
    let dmp = build(DmpConfig::default());
    let nw = dmp.num_params();
    let times = dmp.default_times().to_vec();
    let e = dmp
        .trajectory_distribution(
            &vec![0.0; nw],
            &vec![0.0; nw * nw],
            0.0,
            &[0.0],
            &[0.0],
            &times,
        )
        .unwrap_err();
    assert_eq!(e, MpError::DistributionUnsupported);
    let mp = build(ProMpConfig::default());
    let nw = mp.num_params();
    let e = mp
        .trajectory_distribution(&vec![0.0; nw], &vec![0.0; nw], 0.0, &[0.0], &[0.0], &times)
        .unwrap_err();
    assert_eq!(e.field(), Some("weight_cov"));
    let dist = mp
        .trajectory_distribution(
            &vec![0.0; nw],
            &vec![0.0; nw * nw],
            0.0,
            &[0.0],
            &[0.0],
            &times,
        )
        .expect("zero covariance is a valid (degenerate) distribution");
    let e = dist.log_likelihood(dist.pos_mean(), 0.0).unwrap_err();
    assert!(matches!(e, MpError::NotPositiveDefinite { .. }), "{e}");
    assert_eq!(
        dist.log_likelihood(&[0.0], 1.0).unwrap_err().field(),
        Some("observed_pos")
    );
}
