//! Table tennis on the real model: reset and contexts, the invalid-trajectory path
//! without simulation, the no-hit episode, recorded hits whose terminal rewards are
//! recomputed from the rally, and the black-box form's parameterisation: the initial
//! policy's valid fraction, the normalised times against the seconds, and what a
//! rejected episode counts and reports, also through the registry and the rollout.
//!
//! The tests of the raw wrapper (`black_box()`, built with `BlackBox::new`) give τ and
//! the delay in seconds; `table_tennis::black_box`, which the registry builds, adds the
//! normalised times and the rejection accounting.

use envs::blackbox::ParamMap;
use envs::tasks::table_tennis::{
    self, BALL_START_VEL, BALL_START_Z, DELAY_BOUNDS, FRAME_SKIP, JOINT_HIGH, JOINT_LOW, MAX_STEPS,
    NO_LANDING_DIST, NUM_DOF, OBS_DIM, RewardBranch, START_POS, TAU_BOUNDS, TIME_SIGMAS,
    TableTennis, TableTennisConfig, TimeParams, is_init_state_valid, reward_branch,
};
use envs::{
    BlackBox, Env, EnvError, EpisodeJob, EpisodeOutcome, EpisodicBatchEnv, EpisodicTask, Metric,
    TaskConfig, TrajectoryCheck,
};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// Rounding tolerance for recomputed rewards.
const TOL: f64 = 1e-12;

/// Two episodes of a seeded random search (2000 episodes, weights in ±1, times within
/// their bounds) in which the bat hits the ball: (episode seed, parameters). The first
/// ball lands beyond the net (x < 0), the second on the robot's side.
const HITS: [(u64, [f64; 23]); 2] = [
    (
        596,
        [
            1.1760992803860488,
            0.067287352995575,
            0.2348849608461503,
            0.19109306146413108,
            -0.8849350409518835,
            -0.5170238642799387,
            0.8825151544935339,
            -0.19894078584236086,
            0.3686607351304789,
            0.02079599686453082,
            -0.5206535719845373,
            -0.376210500321962,
            0.9315709336000124,
            0.6601621124872332,
            -0.7769258886535864,
            -0.20485661384466436,
            0.8260374023493264,
            -0.7663270100637207,
            0.3377275274309033,
            -0.6887064299030439,
            -0.8134673225772331,
            -0.33708545509365995,
            0.8775729483731358,
        ],
    ),
    (
        67,
        [
            1.302739050963955,
            0.07171583954405467,
            0.8799668951720059,
            -0.34415755126092584,
            0.07649127406721501,
            -0.8466307159378188,
            -0.04990725737913548,
            0.9707193635177274,
            0.908215323675208,
            0.12338755614324515,
            0.3259638325887031,
            0.4507905956214844,
            0.5442498381820464,
            0.9394342529633251,
            0.8875402042829625,
            0.8928955836651753,
            -0.8230057319039059,
            0.43037057450985894,
            -0.027391482391946997,
            -0.39140971779379097,
            0.27171261285557247,
            -0.9021113691541631,
            0.7196776195078634,
        ],
    ),
];

fn black_box() -> BlackBox<TableTennis> {
    let c = TableTennisConfig::default();
    BlackBox::new(
        "table_tennis_4d_bb",
        &c,
        TableTennis::default_black_box(&c),
        1,
    )
    .expect("bb")
}

fn metric(metrics: &[Metric], name: &str) -> f64 {
    metrics
        .iter()
        .find(|m| m.0 == name)
        .unwrap_or_else(|| panic!("metric {name} missing from {metrics:?}"))
        .1
}

fn near(d: f64) -> f64 {
    1.0 - (d * d).tanh()
}

#[test]
fn reset_places_a_valid_ball_and_the_goal() {
    let mut e = TableTennis::new(&TableTennisConfig::default(), 0).unwrap();
    let mut obs = vec![0.0; OBS_DIM];
    let mut c = [0.0; 4];
    for seed in 0..500 {
        e.sample_context(&mut envs::rng::context_rng(seed), &mut c);
        let [vx, vy, vz] = BALL_START_VEL;
        assert!(
            is_init_state_valid(&[c[0], c[1], BALL_START_Z, vx, vy, vz]),
            "{c:?}"
        );
        assert!(
            (-1.0..=-0.2).contains(&c[0]) && (-0.65..=0.65).contains(&c[1]),
            "{c:?}"
        );
        assert!(
            (-1.0..=-0.2).contains(&c[2]) && (-0.65..=0.65).contains(&c[3]),
            "{c:?}"
        );
    }
    let context = [-0.5, 0.1, -0.7, -0.3];
    e.reset_with_context(&context, 0, &mut obs).unwrap();
    assert_eq!(&obs[..7], &START_POS);
    assert!(obs[7..14].iter().all(|&v| v == 0.0));
    assert_eq!(&obs[14..17], &[-0.5, 0.1, BALL_START_Z]);
    assert_eq!(&obs[17..19], &[-0.7, -0.3]);
    assert_eq!(&e.sim().data().qvel()[7..10], &BALL_START_VEL);
    let body = e.sim().body_id("target_ball").unwrap();
    assert!((e.sim().body_pos(body)[2] - (BALL_START_Z + 0.1)).abs() < TOL);
}

#[test]
fn a_trajectory_outside_the_joint_bounds_is_rejected_without_simulating() {
    let bb = black_box();
    let context = bb.sample_contexts(&[3]).unwrap().remove(0);
    // τ 1 s and delay 0.1 s are valid; joint 0's weights of 4 rad take it past 2.6 rad,
    // and joint 3's of −3 rad below −0.9 rad.
    let mut params = vec![0.0; 23];
    params[0] = 1.0;
    params[1] = 0.1;
    params[2..5].copy_from_slice(&[4.0; 3]);
    params[2 + 3 * 3..2 + 3 * 4].copy_from_slice(&[-3.0; 3]);
    for (tau, time_penalty) in [(1.0, 0.0), (2.0, 3.0 * 0.5), (0.6, 3.0 * 0.2)] {
        params[0] = tau;
        let job = EpisodeJob {
            seed: 3,
            context: context.clone(),
            params: params.clone(),
        };
        let (out, rec) = bb.run_episode_recorded(&job).unwrap();
        assert!(
            out.invalid && out.steps == 0 && rec.steps.is_empty(),
            "{out:?}"
        );
        assert!(!out.success);
        // The penalty from the desired trajectory, entry by entry.
        let n = rec.des_pos.len() as f64;
        let mut excess = 0.0;
        for (i, q) in rec.des_pos.iter().enumerate() {
            let j = i % NUM_DOF;
            excess += (q - JOINT_HIGH[j]).max(0.0) + (JOINT_LOW[j] - q).max(0.0);
        }
        assert!(excess > 0.0);
        let want = -(time_penalty + excess / n);
        assert!(
            (out.ret - want).abs() < TOL,
            "τ {tau}: {} vs {want}",
            out.ret
        );
    }
    // The check itself never steps MuJoCo: a task that was reset and checked has taken
    // no substep and its clock is at 0.
    let mut e = TableTennis::new(&TableTennisConfig::default(), 0).unwrap();
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_context(&context, 3, &mut obs).unwrap();
    let (_, rec) = bb
        .run_episode_recorded(&EpisodeJob {
            seed: 3,
            context: context.clone(),
            params: params.clone(),
        })
        .unwrap();
    let check = e.check_trajectory(&params, &rec.des_pos, &rec.des_vel);
    assert!(matches!(check, TrajectoryCheck::Invalid { penalty } if penalty < 0.0));
    assert_eq!(e.substeps(), 0);
    assert_eq!(e.sim().data().time(), 0.0);
}

#[test]
fn without_a_hit_the_episode_ends_at_the_floor_with_the_no_hit_reward() {
    let bb = black_box();
    let context = bb.sample_contexts(&[5]).unwrap().remove(0);
    let mut params = vec![0.0; 23];
    params[0] = 1.0;
    params[1] = 0.1;
    let job = EpisodeJob {
        seed: 5,
        context,
        params,
    };
    let (out, rec) = bb.run_episode_recorded(&job).unwrap();
    assert!(!out.invalid && !out.success);
    assert!(
        out.steps < MAX_STEPS,
        "the ball reaches the floor before the horizon"
    );
    let last = rec.steps.last().unwrap();
    assert!(last.terminated && !last.truncated);
    assert!(
        rec.steps[..rec.steps.len() - 1]
            .iter()
            .all(|s| s.reward == 0.0)
    );
    assert_eq!(metric(&out.metrics, "hit_ball"), 0.0);
    let want = 0.2 * near(metric(&out.metrics, "min_ball_bat_dist"));
    assert!((out.ret - want).abs() < TOL, "{} vs {want}", out.ret);
}

#[test]
fn recorded_hits_pay_the_landed_branch_with_and_without_the_net_bonus() {
    let bb = black_box();
    for (k, (seed, params)) in HITS.iter().enumerate() {
        let context = bb.sample_contexts(&[*seed]).unwrap().remove(0);
        let job = EpisodeJob {
            seed: *seed,
            context: context.clone(),
            params: params.to_vec(),
        };
        let (out, rec) = bb.run_episode_recorded(&job).unwrap();
        assert_eq!(metric(&out.metrics, "hit_ball"), 1.0, "hit {k}");
        // Replay through the task and read the rally at the end.
        let mut e = TableTennis::new(&TableTennisConfig::default(), 0).unwrap();
        let mut obs = vec![0.0; OBS_DIM];
        e.reset_with_context(&context, *seed, &mut obs).unwrap();
        let mut ret = 0.0;
        for s in &rec.steps {
            let step = e.step(&s.action, &mut obs).unwrap();
            assert_eq!(step.reward, s.reward);
            ret += step.reward;
        }
        assert_eq!(ret, out.ret);
        assert_eq!(e.substeps(), (rec.steps.len() * FRAME_SKIP) as u64);
        let r = *e.rally();
        assert_eq!(reward_branch(&r), RewardBranch::Landed, "hit {k}: {r:?}");
        let p = r.landing.unwrap();
        let goal = e.goal();
        let d_land = ((p[0] - goal[0]).powi(2) + (p[1] - goal[1]).powi(2)).sqrt();
        let bonus = if p[0] < 0.0 { 1.0 } else { 0.0 };
        assert_eq!(
            bonus,
            if k == 0 { 1.0 } else { 0.0 },
            "hit {k} landed at {p:?}"
        );
        let want = 2.0 * near(r.min_ball_bat) + 4.0 * near(d_land) + bonus;
        assert!(
            (out.ret - want).abs() < TOL,
            "hit {k}: {} vs {want}",
            out.ret
        );
        assert_eq!(metric(&out.metrics, "land_dist_error"), d_land);
    }
}

#[test]
fn a_simulation_failure_costs_twenty_five_and_ends_the_episode() {
    let mut e = TableTennis::new(&TableTennisConfig::default(), 0).unwrap();
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_context(&[-0.5, 0.1, -0.7, -0.3], 0, &mut obs)
        .unwrap();
    // A ball speed beyond MuJoCo's limit makes it reset the simulation.
    e.sim_mut().data_mut().qvel_mut()[8] = 1e12;
    let s = e.step(&[0.0; NUM_DOF], &mut obs).unwrap();
    assert!(s.info.unstable && s.terminated);
    assert_eq!(s.reward, -25.0);
    assert!(obs.iter().all(|x| x.is_finite()));
    assert!(
        e.step(&[0.0; NUM_DOF], &mut obs).is_err(),
        "the episode is over"
    );
}

/// The black-box form as `table_tennis::black_box` builds it for `config`.
fn mapped_black_box(config: &TableTennisConfig) -> BlackBox<TableTennis> {
    table_tennis::black_box(
        "table_tennis_4d_bb",
        config,
        TableTennis::default_black_box(config),
        1,
    )
    .expect("bb")
}

/// `n` jobs whose parameters are drawn from the initial policy, N(0, I): contexts and
/// parameters from fixed seeds.
fn initial_policy_jobs(env: &dyn EpisodicBatchEnv, n: usize, seed: u64) -> Vec<EpisodeJob> {
    let seeds: Vec<u64> = (0..n as u64).map(|k| seed * 100_000 + k).collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    EpisodeJob::batch(env, &seeds, |_| StandardNormal.sample(&mut rng)).unwrap()
}

fn valid_fraction(out: &[EpisodeOutcome]) -> f64 {
    out.iter().filter(|o| !o.invalid).count() as f64 / out.len() as f64
}

/// The black-box form as the registry builds it for training (`bbrl train` goes through
/// `make_episodic_with` with the task's default configuration and black-box settings).
fn registry_black_box(config: &TableTennisConfig) -> Box<dyn EpisodicBatchEnv> {
    let config = TaskConfig::TableTennis(config.clone());
    envs::make_episodic_with(
        "table_tennis_4d_bb",
        &config,
        envs::default_black_box(&config),
        1,
    )
    .expect("bb")
}

/// Φ(x) for x ≥ 0 (Abramowitz–Stegun 7.1.26, error < 1.5e-7).
fn normal_cdf(x: f64) -> f64 {
    let z = x / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * z);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    0.5 * (1.0 + (1.0 - poly * (-z * z).exp()))
}

#[test]
fn the_normalised_times_map_the_initial_mean_to_the_middle_and_two_sigmas_to_the_bounds() {
    let c = TableTennisConfig::default();
    assert_eq!(c.time_params, TimeParams::Normalised);
    let bb = mapped_black_box(&c);
    let map = bb.param_map().expect("a map").clone();
    let (tl, th) = TAU_BOUNDS;
    let (dl, dh) = DELAY_BOUNDS;
    let u = |v: f64| {
        let mut p = vec![0.0; 23];
        p[0] = v;
        p[1] = v;
        let mut out = vec![0.0; 23];
        map.apply(&p, &mut out);
        out
    };
    let mid = u(0.0);
    assert!((mid[0] - 0.5 * (tl + th)).abs() < 1e-15 && (mid[1] - 0.5 * (dl + dh)).abs() < 1e-15);
    let hi = u(TIME_SIGMAS);
    let lo = u(-TIME_SIGMAS);
    assert!(
        (hi[0] - th).abs() < 1e-15 && (hi[1] - dh).abs() < 1e-15,
        "{hi:?}"
    );
    assert!(
        (lo[0] - tl).abs() < 1e-15 && (lo[1] - dl).abs() < 1e-15,
        "{lo:?}"
    );
    // The weights are not mapped.
    let mut w: Vec<f64> = (0..23).map(|i| 0.1 * i as f64 - 1.0).collect();
    w[0] = 0.0;
    w[1] = 0.0;
    let mut out = vec![0.0; 23];
    map.apply(&w, &mut out);
    assert_eq!(&out[2..], &w[2..]);
    // The literal reading has no map.
    assert!(
        mapped_black_box(&TableTennisConfig::literal())
            .param_map()
            .is_none()
    );
}

#[test]
fn normalised_parameters_give_the_trajectory_and_verdict_of_their_seconds() {
    // Two implementations of one episode: the mapped wrapper fed u, and the raw wrapper
    // fed the seconds u maps to.
    let mapped = mapped_black_box(&TableTennisConfig::default());
    let raw = black_box();
    let map = mapped.param_map().unwrap().clone();
    for (k, job) in initial_policy_jobs(&mapped, 40, 7).into_iter().enumerate() {
        let mut seconds = vec![0.0; 23];
        map.apply(&job.params, &mut seconds);
        // Keep the simulated cases short: weights small enough, only the check differs.
        let (a, ra) = mapped.run_episode_recorded(&job).unwrap();
        let (b, rb) = raw
            .run_episode_recorded(&EpisodeJob {
                params: seconds.clone(),
                ..job.clone()
            })
            .unwrap();
        assert_eq!(a.invalid, b.invalid, "job {k}");
        let dmax = ra
            .des_pos
            .iter()
            .zip(&rb.des_pos)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(dmax < 1e-12, "job {k}: desired positions differ by {dmax}");
        if a.invalid {
            assert!(
                (a.ret - b.ret).abs() < 1e-12,
                "job {k}: {} vs {}",
                a.ret,
                b.ret
            );
        }
        // u outside ±2 on a time parameter is exactly a time outside its bounds.
        let time_out = job.params[0].abs() > TIME_SIGMAS || job.params[1].abs() > TIME_SIGMAS;
        let secs_out = !(TAU_BOUNDS.0..=TAU_BOUNDS.1).contains(&seconds[0])
            || !(DELAY_BOUNDS.0..=DELAY_BOUNDS.1).contains(&seconds[1]);
        assert_eq!(time_out, secs_out, "job {k}: {:?}", &job.params[..2]);
        if time_out {
            assert!(a.invalid, "job {k}");
        }
    }
}

#[test]
fn the_initial_policy_draws_mostly_valid_trajectories_and_the_literal_one_almost_none() {
    // N(0, I) draws, as the initial policy (mean ≈ 0, std 1) gives them.
    let n = 300;
    let bb = mapped_black_box(&TableTennisConfig::default());
    let jobs = initial_policy_jobs(&bb, n, 11);
    let out = bb.run_episodes(&jobs).unwrap();
    let frac = valid_fraction(&out);
    // From the parameterisation: both times valid with (2Φ(2) − 1)² ≈ 0.911.
    let p_time = (2.0 * normal_cdf(TIME_SIGMAS) - 1.0).powi(2);
    assert!((p_time - 0.9111).abs() < 1e-3, "{p_time}");
    let time_ok = jobs
        .iter()
        .filter(|j| j.params[0].abs() <= TIME_SIGMAS && j.params[1].abs() <= TIME_SIGMAS)
        .count() as f64
        / n as f64;
    // 300 draws: the standard error of p_time is 0.016.
    assert!((time_ok - p_time).abs() < 0.06, "{time_ok} vs {p_time}");
    assert!(frac <= time_ok, "{frac} > {time_ok}");
    eprintln!("valid fraction {frac}, time alone {time_ok}");
    assert!(
        frac >= VALID_BOUND,
        "valid fraction {frac} (time alone {time_ok})"
    );
    // The same draws in seconds: both times valid with
    // (Φ(1.5) − Φ(0.8)) (Φ(0.15) − Φ(0.05)) ≈ 0.0058.
    let p_seconds = (normal_cdf(1.5) - normal_cdf(0.8)) * (normal_cdf(0.15) - normal_cdf(0.05));
    assert!((p_seconds - 0.0058).abs() < 2e-4, "{p_seconds}");
    let literal = mapped_black_box(&TableTennisConfig::literal());
    let frac_literal = valid_fraction(&literal.run_episodes(&jobs).unwrap());
    eprintln!("literal valid fraction {frac_literal}");
    assert!(
        frac_literal <= 0.03,
        "literal valid fraction {frac_literal}"
    );
}

/// Lower bound on the initial policy's valid fraction, times and joint bounds. Measured
/// on these 300 draws: 0.457 (times alone 0.92). The joint bounds reject about half of
/// the draws with valid times whatever the times' units (2000 draws with the times at
/// the centre: 51 % leave a joint bound, joint 7 alone 36 %: it starts at 1.5 rad, 0.7 rad
/// from its bound, and the weights' std is 1 rad).
const VALID_BOUND: f64 = 0.35;

#[test]
fn a_rejected_episode_counts_the_horizon_and_reports_no_hit() {
    let c = TableTennisConfig::default();
    let bb = mapped_black_box(&c);
    let context = bb.sample_contexts(&[3]).unwrap().remove(0);
    // u_τ = 5: τ = 1.15 + 0.175 · 5 = 2.025 s, 0.525 s over; the weights 0 stay inside.
    let mut params = vec![0.0; 23];
    params[0] = 5.0;
    let job = EpisodeJob {
        seed: 3,
        context,
        params,
    };
    let (out, rec) = bb.run_episode_recorded(&job).unwrap();
    assert!(
        out.invalid && !out.success && rec.steps.is_empty(),
        "{out:?}"
    );
    assert_eq!(out.steps, MAX_STEPS);
    let tau = 0.5 * (TAU_BOUNDS.0 + TAU_BOUNDS.1)
        + 5.0 * 0.5 * (TAU_BOUNDS.1 - TAU_BOUNDS.0) / TIME_SIGMAS;
    let want = -3.0 * (tau - TAU_BOUNDS.1);
    assert!((out.ret - want).abs() < 1e-12, "{} vs {want}", out.ret);
    assert_eq!(metric(&out.metrics, "hit_ball"), 0.0);
    assert_eq!(metric(&out.metrics, "ball_returned"), 0.0);
    assert_eq!(metric(&out.metrics, "land_dist_error"), NO_LANDING_DIST);
    // A batch's interactions: the horizon per rejected episode plus the simulated steps.
    let mut ok = job.clone();
    ok.params[0] = 0.0;
    let outs = bb.run_episodes(&[job.clone(), ok]).unwrap();
    assert!(outs[0].invalid && !outs[1].invalid);
    assert!(outs[1].steps > 0 && outs[1].steps <= MAX_STEPS);
    // The literal reading: in seconds (5 s is far outside) and no interactions; the
    // metrics as above.
    let lit = mapped_black_box(&TableTennisConfig::literal());
    let o = lit.run_episodes(&[job]).unwrap().remove(0);
    assert!(o.invalid && o.steps == 0, "{o:?}");
    assert_eq!(metric(&o.metrics, "hit_ball"), 0.0);
    assert!((o.ret + 3.0 * (5.0 - TAU_BOUNDS.1) + 3.0 * (DELAY_BOUNDS.0 - 0.0)).abs() < 1e-12);
}

#[test]
fn a_malformed_parameter_map_is_a_typed_error() {
    let c = TableTennisConfig::default();
    let bad = [
        ParamMap::identity(22),
        ParamMap {
            offset: vec![0.0; 23],
            scale: vec![0.0; 23],
        },
        ParamMap {
            offset: vec![f64::NAN; 23],
            scale: vec![1.0; 23],
        },
    ];
    for map in bad {
        let r = black_box().with_param_map(map.clone());
        assert!(matches!(r, Err(EnvError::InvalidConfig { .. })), "{map:?}");
    }
    // The inverse map recovers the policy's parameters.
    let map = c.param_map(black_box().mp()).unwrap();
    let u: Vec<f64> = (0..23).map(|i| 0.3 * i as f64 - 2.0).collect();
    let mut v = vec![0.0; 23];
    map.apply(&u, &mut v);
    let back = map.invert(&v);
    assert!(u.iter().zip(&back).all(|(a, b)| (a - b).abs() < 1e-12));
}

#[test]
fn the_registry_builds_the_normalised_form_that_counts_rejections() {
    // The initial policy's draws, N(0, I) (Table 6: initial_std 1), through the registry.
    let n = 300;
    let default = envs::make_episodic("table_tennis_4d_bb", 1).expect("bb");
    assert_eq!(
        envs::default_config("table_tennis_4d_bb").unwrap(),
        TaskConfig::TableTennis(TableTennisConfig::default())
    );
    let jobs = initial_policy_jobs(&*default, n, 13);
    let out = default.run_episodes(&jobs).unwrap();
    let rejected = 1.0 - valid_fraction(&out);
    eprintln!("registry: rejected fraction {rejected}");
    // docs/envs.md: 54 % of the initial policy's draws rejected (8 % for the times,
    // about half of the rest for the joint bounds); 300 draws: standard error 0.03.
    assert!(
        (0.42..=0.66).contains(&rejected),
        "rejected fraction {rejected} through the registry"
    );
    // A rejected episode counts the horizon and reports no hit, as documented; a
    // simulated one its steps.
    for (k, o) in out.iter().enumerate() {
        if o.invalid {
            assert_eq!(o.steps, MAX_STEPS, "job {k}");
            assert_eq!(metric(&o.metrics, "hit_ball"), 0.0, "job {k}");
            assert_eq!(metric(&o.metrics, "ball_returned"), 0.0, "job {k}");
            assert_eq!(
                metric(&o.metrics, "land_dist_error"),
                NO_LANDING_DIST,
                "job {k}"
            );
        } else {
            assert!(o.steps > 0 && o.steps <= MAX_STEPS, "job {k}: {o:?}");
        }
    }
    // The same outcomes as `table_tennis::black_box` and as the explicit configuration.
    let head = &jobs[..40];
    let mapped = mapped_black_box(&TableTennisConfig::default());
    let explicit = registry_black_box(&TableTennisConfig::default());
    assert_eq!(mapped.run_episodes(head).unwrap(), out[..40]);
    assert_eq!(explicit.run_episodes(head).unwrap(), out[..40]);

    // The literal reading through the same registry: τ and delay in seconds, far more
    // rejections (from the parameterisation at least 99.4 %), none of them counted.
    let literal = registry_black_box(&TableTennisConfig::literal());
    let out = literal.run_episodes(&jobs).unwrap();
    let rejected_literal = 1.0 - valid_fraction(&out);
    eprintln!("registry, literal: rejected fraction {rejected_literal}");
    assert!(
        rejected_literal >= 0.97,
        "literal rejected fraction {rejected_literal}"
    );
    for o in out.iter().filter(|o| o.invalid) {
        assert_eq!(o.steps, 0, "{o:?}");
    }
}

#[test]
fn a_rejected_episode_counts_the_configured_steps_through_the_registry() {
    for steps in [MAX_STEPS, 0, 1] {
        let config = TableTennisConfig {
            rejected_episode_steps: steps,
            ..TableTennisConfig::default()
        };
        let env = registry_black_box(&config);
        let context = env.sample_contexts(&[3]).unwrap().remove(0);
        // u_τ = 5 is beyond the normalised range (|u| ≤ 2); u = 0 is its middle.
        let mut params = vec![0.0; 23];
        params[0] = 5.0;
        let rejected = EpisodeJob {
            seed: 3,
            context,
            params,
        };
        let mut valid = rejected.clone();
        valid.params[0] = 0.0;
        let out = env.run_episodes(&[rejected, valid]).unwrap();
        assert!(
            out[0].invalid && out[0].steps == steps,
            "{steps}: {:?}",
            out[0]
        );
        assert_eq!(metric(&out[0].metrics, "land_dist_error"), NO_LANDING_DIST);
        assert!(!out[1].invalid && out[1].steps > 0, "{steps}: {:?}", out[1]);
    }
}

#[test]
fn a_rollout_of_the_black_box_task_runs_the_registry_form() {
    let env = envs::make_episodic("table_tennis_4d_bb", 1).unwrap();
    // Zero parameters: both times at the middle of their ranges, the arm holding its
    // start posture; valid in normalised units (in seconds τ = 0 would be rejected).
    for (params, invalid) in [
        (vec![0.0; 23], false),
        (
            {
                let mut p = vec![0.0; 23];
                p[1] = -3.0;
                p
            },
            true,
        ),
    ] {
        let req = envs::RolloutRequest {
            task: "table_tennis_4d_bb".into(),
            seed: 4,
            params: Some(params.clone()),
            ..envs::RolloutRequest::default()
        };
        let doc = envs::rollout_json(&req).expect("rollout");
        let context: Vec<f64> = serde_json::from_value(doc["context"].clone()).unwrap();
        let out = env
            .run_episodes(&[EpisodeJob {
                seed: 4,
                context,
                params,
            }])
            .unwrap()
            .remove(0);
        assert_eq!(out.invalid, invalid, "{out:?}");
        assert_eq!(doc["final"]["invalid"].as_bool(), Some(invalid));
        assert_eq!(doc["final"]["return"].as_f64().unwrap(), out.ret);
        assert_eq!(doc["final"]["steps"].as_u64(), Some(out.steps as u64));
    }
}
