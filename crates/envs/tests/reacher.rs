//! The 5-link reacher on the real model: reset, goal region, rewards from the pre-step
//! state.

use envs::Env;
use envs::tasks::reacher::{GoalRegion, MAX_STEPS, OBS_DIM, Reacher, ReacherConfig, ReacherReward};

/// Rounding tolerance of recomputed rewards and positions.
const TOL: f64 = 1e-12;

fn reacher(reward: ReacherReward) -> Reacher {
    Reacher::new(
        &ReacherConfig {
            reward,
            ..ReacherConfig::default()
        },
        0,
    )
    .expect("reacher")
}

fn action(t: usize) -> [f64; 5] {
    std::array::from_fn(|k| 0.8 * (0.1 * t as f64 + 0.7 * k as f64).sin())
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[test]
fn reset_places_the_goal_and_stretches_the_arm() {
    let mut r = reacher(ReacherReward::Dense);
    let mut obs = vec![0.0; OBS_DIM];
    r.reset_with_context(&[0.12, 0.31], 0, &mut obs).unwrap();
    assert_eq!(&obs[..5], &[1.0; 5], "cos q");
    assert_eq!(&obs[5..10], &[0.0; 5], "sin q");
    assert!(
        (obs[10] - 0.12).abs() < TOL && (obs[11] - 0.31).abs() < TOL,
        "goal {:?}",
        &obs[10..12]
    );
    assert_eq!(&obs[12..17], &[0.0; 5], "q̇");
    // Stretched out along x: the tip is at 4 × 0.1 + 0.11 = 0.51 m.
    assert!(
        (obs[17] - (0.51 - 0.12)).abs() < TOL
            && (obs[18] + 0.31).abs() < TOL
            && obs[19].abs() < TOL
    );
}

#[test]
fn goals_fill_the_upper_half_disk_or_the_full_disk() {
    for (region, lower_half) in [
        (GoalRegion::UpperHalfDisk, false),
        (GoalRegion::FullDisk, true),
    ] {
        let r = Reacher::new(
            &ReacherConfig {
                goal_region: region,
                ..ReacherConfig::default()
            },
            0,
        )
        .unwrap();
        let mut c = [0.0; 2];
        let mut seen_lower = false;
        for seed in 0..400 {
            r.sample_context(&mut envs::rng::context_rng(seed), &mut c);
            assert!(norm(&c) < 0.5, "{c:?}");
            assert!(lower_half || c[1] >= 0.0, "{c:?}");
            seen_lower |= c[1] < 0.0;
        }
        assert_eq!(seen_lower, lower_half, "{region:?}");
    }
}

#[test]
fn dense_reward_reads_the_state_before_the_step() {
    let mut r = reacher(ReacherReward::Dense);
    let mut obs = vec![0.0; OBS_DIM];
    r.reset_with_context(&[-0.2, 0.25], 1, &mut obs).unwrap();
    for t in 0..MAX_STEPS {
        let before = norm(&obs[17..20]);
        let a = action(t);
        let s = r.step(&a, &mut obs).unwrap();
        let want = -before - a.iter().map(|x| x * x).sum::<f64>();
        assert!(
            (s.reward - want).abs() < TOL,
            "step {t}: {} vs {want}",
            s.reward
        );
        assert!(!s.terminated && s.truncated == (t + 1 == MAX_STEPS));
    }
}

#[test]
fn sparse_reward_pays_at_the_last_step_from_the_state_before_it() {
    let mut r = reacher(ReacherReward::Sparse);
    let mut obs = vec![0.0; OBS_DIM];
    r.reset_with_context(&[0.3, 0.1], 2, &mut obs).unwrap();
    for t in 0..MAX_STEPS {
        let (dist, qd2) = (
            norm(&obs[17..20]),
            obs[12..17].iter().map(|v| v * v).sum::<f64>(),
        );
        let a = action(t);
        let ctrl = a.iter().map(|x| x * x).sum::<f64>();
        let s = r.step(&a, &mut obs).unwrap();
        let want = if t + 1 == MAX_STEPS {
            -ctrl - 200.0 * dist - 10.0 * qd2
        } else {
            -ctrl
        };
        assert!(
            (s.reward - want).abs() < 1e-9,
            "step {t}: {} vs {want}",
            s.reward
        );
        if t + 1 == MAX_STEPS {
            assert!(qd2 > 0.0 && dist > 0.0, "the final terms are exercised");
        }
    }
}
