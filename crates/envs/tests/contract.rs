//! The same contract for every registered task: reset and step work, observations and
//! rewards are finite, an episode ends at the horizon at the latest (earlier only by
//! termination), the same seed replays
//! bit-identically and different seeds differ.

use envs::rng::{TaskRng, uniform};
use envs::{EpisodeJob, StepOutcome, TaskKind};
use rand::SeedableRng;

/// Registered names per kind: box pushing (3), reacher (2), hopper jump (1), beer pong
/// (1), table tennis (1), Meta-World (50).
const NUM_FAMILIES_AND_VARIANTS: usize = 58;
/// The Meta-World names are checked in this many groups, one `#[test]` each, so the
/// harness runs them in parallel.
const METAWORLD_GROUPS: usize = 7;
/// The step-based names of the other families likewise.
const OTHER_GROUPS: usize = 3;

/// Which registered names a test checks: the `g`-th of the interleaved groups of the
/// other families' names ([`OTHER_GROUPS`]) or of the Meta-World names
/// ([`METAWORLD_GROUPS`]).
#[derive(Clone, Copy)]
enum Part {
    Other(usize),
    MetaWorld(usize),
}

/// The registered names of `kind` in `part`.
fn names_of(kind: TaskKind, part: Part) -> Vec<&'static str> {
    let names = envs::task_names_of(kind);
    assert_eq!(names.len(), NUM_FAMILIES_AND_VARIANTS);
    let (mw, other): (Vec<_>, Vec<_>) =
        names.into_iter().partition(|n| n.starts_with("metaworld_"));
    let (names, groups, g) = match part {
        Part::Other(g) => (other, OTHER_GROUPS, g),
        Part::MetaWorld(g) => (mw, METAWORLD_GROUPS, g),
    };
    names
        .into_iter()
        .enumerate()
        .filter(|(i, _)| i % groups == g)
        .map(|(_, n)| n)
        .collect()
}

/// Every name of `kind`, all groups of both parts.
fn all_of(kind: TaskKind) -> Vec<&'static str> {
    (0..OTHER_GROUPS)
        .map(Part::Other)
        .chain((0..METAWORLD_GROUPS).map(Part::MetaWorld))
        .flat_map(|p| names_of(kind, p))
        .collect()
}
/// Black-box weights are drawn from ±this; learned times uniformly within their bounds.
const WEIGHT_RANGE: f64 = 0.5;

/// Copies per step-based batch.
const NUM_ENVS: usize = 2;

/// One full episode of every copy with seeded random actions; returns every observation
/// and reward, and checks the per-step contract on the way.
fn step_rollout(name: &str, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut env = envs::make_vec_env(name, NUM_ENVS).expect(name);
    let spec = env.spec().clone();
    assert_eq!(spec.name, name);
    let (n, od, ad) = (env.num_envs(), spec.obs_dim, spec.act_dim);
    let mut obs = vec![0.0; n * od];
    let mut final_obs = vec![f64::NAN; n * od];
    let mut out = vec![StepOutcome::default(); n];
    env.reset_all(seed, &mut obs).expect("reset");
    let mut trace = obs.clone();
    let mut rewards = Vec::new();
    let mut rng = TaskRng::seed_from_u64(seed);
    // Steps since each copy's last reset: an episode ends at the horizon at the latest,
    // earlier only by termination (the copy then starts its next episode).
    let mut len = vec![0usize; n];
    let mut episodes = 0;
    for t in 1..=spec.max_steps {
        let actions: Vec<f64> = (0..n * ad).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
        env.step_all(&actions, &mut obs, &mut final_obs, &mut out)
            .expect("step");
        for (i, o) in out.iter().enumerate() {
            assert!(
                o.reward.is_finite(),
                "{name}: reward {} at step {t}",
                o.reward
            );
            len[i] += 1;
            let ended = o.terminated || o.truncated;
            assert!(
                ended || len[i] < spec.max_steps,
                "{name}: copy {i} ran past the horizon"
            );
            assert!(
                !ended || len[i] == spec.max_steps || o.terminated,
                "{name}: copy {i} ended after {} steps without terminating",
                len[i]
            );
            if ended {
                len[i] = 0;
                episodes += 1;
            }
            assert!(
                o.metrics.iter().all(|m| m.1.is_finite()),
                "{name}: {:?}",
                o.metrics
            );
            rewards.push(o.reward);
        }
        assert!(
            obs.iter().all(|x| x.is_finite()),
            "{name}: observation at step {t}"
        );
        trace.extend_from_slice(&obs);
    }
    assert!(episodes >= n, "{name}: only {episodes} episodes ended");
    // Every copy ended an episode: final_obs holds last observations.
    assert!(
        final_obs.iter().all(|x| x.is_finite()),
        "{name}: final observation"
    );
    trace.extend_from_slice(&final_obs);
    (trace, rewards)
}

/// The step-based contract for each of `names`.
fn step_based_contract(names: &[&str]) {
    assert!(!names.is_empty());
    for &name in names {
        let (obs_a, rew_a) = step_rollout(name, 1);
        let (obs_b, rew_b) = step_rollout(name, 1);
        let (obs_c, _) = step_rollout(name, 2);
        let same = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
        };
        assert!(
            same(&obs_a, &obs_b) && same(&rew_a, &rew_b),
            "{name}: seed 1 does not replay"
        );
        assert!(
            !same(&obs_a, &obs_c),
            "{name}: seeds 1 and 2 give the same episode"
        );
        let info = envs::task_info(name).unwrap();
        assert_eq!(info.kind, TaskKind::StepBased);
        assert_eq!(info.num_params, 0);
        assert!(obs_a.len() % info.obs_dim == 0);
    }
}

/// The black-box contract for each of `names`.
fn black_box_contract(names: &[&str]) {
    assert!(!names.is_empty());
    for &name in names {
        let env = envs::make_episodic(name, 2).expect(name);
        let seeds = [10, 11, 12];
        let contexts = env.sample_contexts(&seeds).unwrap();
        assert_eq!(
            contexts,
            env.sample_contexts(&seeds).unwrap(),
            "{name}: contexts replay"
        );
        assert_ne!(
            contexts[0], contexts[1],
            "{name}: contexts of different seeds"
        );
        assert!(contexts.iter().all(|c| c.len() == env.context_dim()));
        let mut rng = TaskRng::seed_from_u64(5);
        let mp = envs::default_black_box(&envs::default_config(name).unwrap())
            .mp
            .build()
            .unwrap();
        let (lo, hi) = mp.param_bounds();
        let jobs: Vec<EpisodeJob> = seeds
            .iter()
            .zip(&contexts)
            .map(|(&seed, c)| EpisodeJob {
                seed,
                context: c.clone(),
                params: (0..env.num_params())
                    .map(|k| {
                        if lo[k].is_finite() && hi[k].is_finite() {
                            uniform(&mut rng, lo[k], hi[k])
                        } else {
                            uniform(&mut rng, -WEIGHT_RANGE, WEIGHT_RANGE)
                        }
                    })
                    .collect(),
            })
            .collect();
        let a = env.run_episodes(&jobs).unwrap();
        let b = env.run_episodes(&jobs).unwrap();
        assert_eq!(a, b, "{name}: does not replay");
        for o in &a {
            assert!(o.ret.is_finite(), "{name}: return {}", o.ret);
            assert!(
                o.steps >= 1 && o.steps <= env.episode_steps(),
                "{name}: episode length {}",
                o.steps
            );
            assert!(!o.invalid);
            assert!(o.metrics.iter().all(|m| m.1.is_finite()));
        }
        // Return or final metrics: a reward that stays 0 until a grasp (Meta-World's
        // pick-place-wall) can give two random episodes the same return.
        assert_ne!(
            (a[0].ret, &a[0].metrics),
            (a[1].ret, &a[1].metrics),
            "{name}: different episodes, same outcome"
        );
    }
}

#[test]
fn every_step_based_task_keeps_the_contract_other_0() {
    step_based_contract(&names_of(TaskKind::StepBased, Part::Other(0)));
}

#[test]
fn every_step_based_task_keeps_the_contract_other_1() {
    step_based_contract(&names_of(TaskKind::StepBased, Part::Other(1)));
}

#[test]
fn every_step_based_task_keeps_the_contract_other_2() {
    step_based_contract(&names_of(TaskKind::StepBased, Part::Other(2)));
}

#[test]
fn every_black_box_task_keeps_the_contract() {
    let names: Vec<_> = (0..OTHER_GROUPS)
        .flat_map(|g| names_of(TaskKind::BlackBox, Part::Other(g)))
        .collect();
    black_box_contract(&names);
    assert!(envs::make_episodic("no_such_task_bb", 1).is_err());
}

#[test]
fn every_step_based_metaworld_task_keeps_the_contract_group_0() {
    step_based_contract(&names_of(TaskKind::StepBased, Part::MetaWorld(0)));
}

#[test]
fn every_step_based_metaworld_task_keeps_the_contract_group_1() {
    step_based_contract(&names_of(TaskKind::StepBased, Part::MetaWorld(1)));
}

#[test]
fn every_step_based_metaworld_task_keeps_the_contract_group_2() {
    step_based_contract(&names_of(TaskKind::StepBased, Part::MetaWorld(2)));
}

#[test]
fn every_step_based_metaworld_task_keeps_the_contract_group_3() {
    step_based_contract(&names_of(TaskKind::StepBased, Part::MetaWorld(3)));
}

#[test]
fn every_step_based_metaworld_task_keeps_the_contract_group_4() {
    step_based_contract(&names_of(TaskKind::StepBased, Part::MetaWorld(4)));
}

#[test]
fn every_step_based_metaworld_task_keeps_the_contract_group_5() {
    step_based_contract(&names_of(TaskKind::StepBased, Part::MetaWorld(5)));
}

#[test]
fn every_step_based_metaworld_task_keeps_the_contract_group_6() {
    step_based_contract(&names_of(TaskKind::StepBased, Part::MetaWorld(6)));
}

#[test]
fn every_black_box_metaworld_task_keeps_the_contract_group_0() {
    black_box_contract(&names_of(TaskKind::BlackBox, Part::MetaWorld(0)));
}

#[test]
fn every_black_box_metaworld_task_keeps_the_contract_group_1() {
    black_box_contract(&names_of(TaskKind::BlackBox, Part::MetaWorld(1)));
}

#[test]
fn every_black_box_metaworld_task_keeps_the_contract_group_2() {
    black_box_contract(&names_of(TaskKind::BlackBox, Part::MetaWorld(2)));
}

#[test]
fn every_black_box_metaworld_task_keeps_the_contract_group_3() {
    black_box_contract(&names_of(TaskKind::BlackBox, Part::MetaWorld(3)));
}

#[test]
fn every_black_box_metaworld_task_keeps_the_contract_group_4() {
    black_box_contract(&names_of(TaskKind::BlackBox, Part::MetaWorld(4)));
}

#[test]
fn every_black_box_metaworld_task_keeps_the_contract_group_5() {
    black_box_contract(&names_of(TaskKind::BlackBox, Part::MetaWorld(5)));
}

#[test]
fn every_black_box_metaworld_task_keeps_the_contract_group_6() {
    black_box_contract(&names_of(TaskKind::BlackBox, Part::MetaWorld(6)));
}

#[test]
fn the_groups_cover_every_name() {
    for kind in [TaskKind::StepBased, TaskKind::BlackBox] {
        let mut all = all_of(kind);
        all.sort_unstable();
        let mut want = envs::task_names_of(kind);
        want.sort_unstable();
        assert_eq!(all, want);
    }
}
