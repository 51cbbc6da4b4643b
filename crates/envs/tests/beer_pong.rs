//! Beer pong on the real model: the ball held until the release and free after it, a
//! throw into the cup, every contact case on constructed states, the release penalties
//! with the raw release time, the step-based form against the episodic one.

use envs::tasks::beer_pong::{
    BeerPong, BeerPongConfig, BeerPongForm, BeerPongInfo, BeerPongPreset, ContactCase, DT,
    FIXED_RELEASE_STEP, MAX_STEPS, NUM_DOF, OBS_DIM, START_POS, STEP_BASED_STEPS,
};
use envs::{BlackBox, Env, EpisodeJob, EpisodicBatchEnv, EpisodicTask, Metric, Step};

/// Rounding tolerance for recomputed rewards.
const TOL: f64 = 1e-12;
/// Rounding tolerance of the ball's free-flight second differences (m).
const FLIGHT_TOL: f64 = 1e-9;
/// Parameters of a throw found by a seeded random search (release 0.307 s, weights
/// within ±3 rad); with the cup far away its ball crosses the cup-top height descending,
/// in free flight, at about (−0.29, −3.09).
const THROW: [f64; 15] = [
    0.30748129416724,
    -0.5902454837838595,
    -1.2230043032121924,
    -1.870913302657544,
    2.621458846228819,
    1.5205712059706142,
    1.5283205360691907,
    -2.0861317050257475,
    -0.3942450375550468,
    2.5645763017100247,
    2.0444877004021205,
    2.960199243796284,
    1.2752297887327204,
    2.8829484136051136,
    1.335499448382822,
];
/// A cup position the throw never comes near (m).
const FAR_CUP: [f64; 2] = [1.42, -4.05];

fn config(form: BeerPongForm) -> BeerPongConfig {
    BeerPongConfig::new(form, BeerPongPreset::Code)
}

fn env(form: BeerPongForm) -> BeerPong {
    BeerPong::new(&config(form), 0).expect("beer pong")
}

fn black_box() -> BlackBox<BeerPong> {
    let c = config(BeerPongForm::Episodic);
    BlackBox::new("beer_pong_bb", &c, BeerPong::default_black_box(&c), 1).expect("bb")
}

fn metric(metrics: &[Metric], name: &str) -> f64 {
    metrics
        .iter()
        .find(|m| m.0 == name)
        .unwrap_or_else(|| panic!("metric {name} missing from {metrics:?}"))
        .1
}

/// Runs an episodic-form episode to its end with zero action from a constructed ball
/// state (released from the start); returns the last step.
fn drop_ball(ball: [f64; 3], cup: [f64; 2]) -> Step<BeerPongInfo> {
    let mut e = env(BeerPongForm::Episodic);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_context(&cup, 0, &mut obs).unwrap();
    e.set_release_time(0.0);
    e.sim_mut().data_mut().qpos_mut()[7..10].copy_from_slice(&ball);
    e.sim_mut().forward();
    for _ in 0..MAX_STEPS {
        let s = e.step(&[0.0; NUM_DOF], &mut obs).unwrap();
        if s.terminated || s.truncated {
            return s;
        }
    }
    unreachable!("the episode ends at its horizon");
}

#[test]
fn reset_puts_the_ball_in_the_hand_and_the_cup_at_the_context() {
    let mut e = env(BeerPongForm::StepBased);
    let mut obs = vec![0.0; OBS_DIM];
    for cup in [[0.3, -2.0], [-1.2, -3.9]] {
        e.reset_with_context(&cup, 0, &mut obs).unwrap();
        assert_eq!(e.ball_pos(), e.hand_pos());
        let q = &e.sim().data().qpos()[..NUM_DOF];
        assert_eq!(q, &START_POS);
        let (top, bottom) = (e.cup_top(), e.cup_bottom());
        // The cup body is rotated by 90° about x: its local y is the world's z.
        assert!((top[0] - cup[0]).abs() < 1e-9 && (bottom[0] - cup[0]).abs() < 1e-9);
        assert!(top[2] > bottom[2], "top {top:?} bottom {bottom:?}");
        assert_eq!(&obs[27..29], &cup);
        let ball = e.ball_pos();
        for k in 0..3 {
            assert!((obs[21 + k] - (ball[k] - bottom[k])).abs() < TOL);
            assert!((obs[24 + k] - (ball[k] - top[k])).abs() < TOL);
        }
    }
}

#[test]
fn the_ball_stays_in_the_hand_until_the_release_and_leaves_it_after() {
    let mut e = env(BeerPongForm::Episodic);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_context(&FAR_CUP, 0, &mut obs).unwrap();
    // 0.305 s = 30.5 steps: held in steps 0 … 30, free from step 31.
    e.set_release_time(0.305);
    let swing = [0.0, -0.5, 0.0, -0.5, 0.0, 0.0, 0.0];
    let g = -e.sim().model().opt().gravity[2];
    let mut z = Vec::new();
    for k in 0..MAX_STEPS {
        let s = e.step(&swing, &mut obs).unwrap();
        let gap = envs::math::dist3(e.ball_pos(), e.hand_pos());
        if k <= 30 {
            assert!(s.info.ball_held, "step {k}");
            assert_eq!(gap, 0.0, "step {k}: the ball is {gap} m from the hand");
        } else {
            assert!(!s.info.ball_held, "step {k}");
            assert!(gap > 0.0, "step {k}");
            if s.info.contacts != Default::default() {
                break; // the ball reached the floor
            }
            z.push(e.ball_pos()[2]);
        }
    }
    assert!(z.len() >= 5, "only {} steps of free flight", z.len());
    // Free flight: semi-implicit Euler gives a second difference of exactly −g (2h)² per
    // control step of two substeps h.
    let want = -g * DT * DT;
    let worst = z
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0] - want).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < FLIGHT_TOL,
        "second differences off by up to {worst} m"
    );
    let gap = envs::math::dist3(e.ball_pos(), e.hand_pos());
    assert!(gap > 0.05, "the ball left the hand by only {gap} m");
}

#[test]
fn a_throw_into_the_cup_takes_the_in_cup_branch_and_succeeds() {
    let bb = black_box();
    // First with the cup out of the way: where does the ball come down through the height
    // of the cup's top?
    let far = EpisodeJob {
        seed: 0,
        context: FAR_CUP.to_vec(),
        params: THROW.to_vec(),
    };
    let (_, rec) = bb.run_episode_recorded(&far).unwrap();
    let mut probe = env(BeerPongForm::Episodic);
    let mut obs = vec![0.0; OBS_DIM];
    probe.reset_with_context(&FAR_CUP, 0, &mut obs).unwrap();
    let top = probe.cup_top();
    let offset = [top[0] - FAR_CUP[0], top[1] - FAR_CUP[1]];
    let ball_at = |o: &[f64]| [o[24] + top[0], o[25] + top[1], o[26] + top[2]];
    let release_step = (THROW[0] / DT).ceil() as usize;
    let mut crossing = None;
    for t in release_step + 1..rec.steps.len() {
        let (a, b) = (ball_at(&rec.steps[t - 1].obs), ball_at(&rec.steps[t].obs));
        if a[2] > top[2] && b[2] <= top[2] {
            let w = (a[2] - top[2]) / (a[2] - b[2]);
            crossing = Some([a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])]);
            break;
        }
    }
    let crossing = crossing.expect("the ball comes down through the cup-top height");
    // Then with the cup's top at that point.
    let cup = vec![crossing[0] - offset[0], crossing[1] - offset[1]];
    let job = EpisodeJob {
        seed: 0,
        context: cup.clone(),
        params: THROW.to_vec(),
    };
    let out = bb
        .run_episodes(std::slice::from_ref(&job))
        .unwrap()
        .remove(0);
    assert!(out.success, "cup at {cup:?}: {out:?}");
    assert_eq!(metric(&out.metrics, "ball_in_cup"), 1.0);
    assert_eq!(metric(&out.metrics, "table_contact_first"), 1.0);
    // Replayed through the task directly, the last step pays the in-cup branch.
    let (_, rec) = bb.run_episode_recorded(&job).unwrap();
    let mut e = env(BeerPongForm::Episodic);
    e.reset_with_context(&cup, 0, &mut obs).unwrap();
    e.begin_episode(&THROW).unwrap();
    let mut ret = 0.0;
    let mut last = None;
    for s in &rec.steps {
        let step = e.step(&s.action, &mut obs).unwrap();
        assert_eq!(step.reward, s.reward);
        ret += step.reward;
        last = Some(step);
    }
    let last = last.unwrap();
    assert_eq!(ret, out.ret);
    assert_eq!(last.info.contacts.case(), ContactCase::InCup);
    assert!(last.info.success && last.truncated);
    let want = -last.info.bottom_dist.powi(2);
    assert!(
        (last.info.terms.task - want).abs() < TOL,
        "{:?} vs {want}",
        last.info.terms
    );
    assert_eq!(last.info.terms.release, 0.0);
}

#[test]
fn each_contact_case_on_the_model() {
    let cup = [0.0, -2.5];
    let mut e = env(BeerPongForm::Episodic);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_context(&cup, 0, &mut obs).unwrap();
    let bottom = e.cup_bottom();
    // On the table, on the floor beside the table, inside the cup, and in the air far
    // from everything (it falls to the floor: ground first too, so the no-contact case is
    // a ball held above the table by releasing it never).
    let cases = [
        ([0.8, -2.0, 0.9], ContactCase::Table),
        ([2.5, 0.5, 0.2], ContactCase::GroundFirst),
        ([bottom[0], bottom[1], bottom[2] + 0.05], ContactCase::InCup),
    ];
    for (ball, want) in cases {
        let s = drop_ball(ball, cup);
        assert_eq!(
            s.info.contacts.case(),
            want,
            "ball from {ball:?}: {:?}",
            s.info
        );
        assert!(s.info.final_step && s.truncated);
        assert_eq!(s.info.success, want == ContactCase::InCup);
        let i = &s.info;
        let d_min = i.min_top_dist.powi(2);
        let d_bottom = i.bottom_dist.powi(2);
        let task = match want {
            ContactCase::Table => -2.0 - d_min - 0.5 * d_bottom,
            ContactCase::InCup => -d_bottom,
            _ => f64::NAN,
        };
        if want != ContactCase::GroundFirst {
            assert!(
                (i.terms.task - task).abs() < TOL,
                "{want:?}: {:?} vs {task}",
                i.terms
            );
        } else {
            // −4 − d_min² − 0.5 d_bottom² − 2 d_ground²: the ground term makes it lower.
            assert!(
                i.terms.task < -4.0 - d_min - 0.5 * d_bottom,
                "{:?}",
                i.terms
            );
        }
        // Released at 0 s: the release penalty −30 − 10 · 0.1².
        assert!((i.terms.release - (-30.1)).abs() < TOL, "{:?}", i.terms);
    }
    // No contact: the ball held in the hand all episode (release after the end).
    let mut e = env(BeerPongForm::Episodic);
    e.reset_with_context(&cup, 0, &mut obs).unwrap();
    e.set_release_time(5.0);
    let mut last = None;
    for _ in 0..MAX_STEPS {
        last = Some(e.step(&[0.0; NUM_DOF], &mut obs).unwrap());
    }
    let i = last.unwrap().info;
    assert_eq!(i.contacts.case(), ContactCase::NoContact, "{i:?}");
    let want = -4.0 - i.min_top_dist.powi(2) - 0.5 * i.bottom_dist.powi(2);
    assert!((i.terms.task - want).abs() < TOL, "{:?} vs {want}", i.terms);
    assert!((i.terms.release - (-30.0 - 10.0 * 16.0)).abs() < TOL);
}

#[test]
fn the_release_time_is_the_raw_tau() {
    let bb = black_box();
    for (b, penalty) in [
        (0.05, -30.0 - 10.0 * 0.05f64.powi(2)),
        (0.5, 0.0),
        (4.0, -30.0 - 10.0 * 9.0),
    ] {
        let mut params = vec![0.0; 15];
        params[0] = b;
        let job = EpisodeJob {
            seed: 1,
            context: FAR_CUP.to_vec(),
            params,
        };
        let (out, rec) = bb.run_episode_recorded(&job).unwrap();
        assert_eq!(metric(&out.metrics, "release_time"), b);
        // The release penalty is in the last reward: replay the episode's actions.
        let mut e = env(BeerPongForm::Episodic);
        let mut obs = vec![0.0; OBS_DIM];
        e.reset_with_context(&FAR_CUP, 1, &mut obs).unwrap();
        e.begin_episode(&job.params).unwrap();
        let mut last = None;
        for s in &rec.steps {
            last = Some(e.step(&s.action, &mut obs).unwrap());
        }
        let terms = last.unwrap().info.terms;
        assert!((terms.release - penalty).abs() < TOL, "B = {b}: {terms:?}");
    }
}

#[test]
fn the_step_based_form_sums_the_rest_of_the_throw_into_its_last_step() {
    let mut sb = env(BeerPongForm::StepBased);
    let mut ep = env(BeerPongForm::Episodic);
    assert_eq!(sb.spec().max_steps, STEP_BASED_STEPS);
    let (mut o1, mut o2) = (vec![0.0; OBS_DIM], vec![0.0; OBS_DIM]);
    let cup = [0.2, -2.2];
    sb.reset_with_context(&cup, 0, &mut o1).unwrap();
    ep.reset_with_context(&cup, 0, &mut o2).unwrap();
    assert_eq!(ep.release_time(), FIXED_RELEASE_STEP as f64 * DT);
    let action = |k: usize| -> [f64; NUM_DOF] {
        std::array::from_fn(|j| 0.5 * (0.1 * k as f64 + j as f64).sin())
    };
    for k in 0..FIXED_RELEASE_STEP {
        let a = sb.step(&action(k), &mut o1).unwrap();
        let b = ep.step(&action(k), &mut o2).unwrap();
        assert_eq!(a.reward, b.reward, "step {k}");
        assert!(!a.terminated && !a.truncated);
        assert_eq!(o1, o2);
    }
    // The last step ignores its action and simulates the remaining steps with zeros.
    let last = sb.step(&[1.0; NUM_DOF], &mut o1).unwrap();
    let mut sum = 0.0;
    let mut n = 0;
    loop {
        let s = ep.step(&[0.0; NUM_DOF], &mut o2).unwrap();
        sum += s.reward;
        n += 1;
        if s.terminated || s.truncated {
            break;
        }
    }
    assert_eq!(n, MAX_STEPS - FIXED_RELEASE_STEP);
    assert_eq!(last.reward, sum);
    assert_eq!(o1, o2);
    assert!(last.terminated && !last.truncated);
    assert!(
        sb.step(&[0.0; NUM_DOF], &mut o1).is_err(),
        "the episode is over"
    );
}

#[test]
fn a_simulation_failure_costs_thirty_and_ends_the_episode() {
    let mut e = env(BeerPongForm::Episodic);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_context(&FAR_CUP, 0, &mut obs).unwrap();
    // A ball speed beyond MuJoCo's limit makes it reset the simulation.
    e.set_release_time(0.0);
    e.sim_mut().data_mut().qvel_mut()[8] = 1e12;
    let s = e.step(&[0.0; NUM_DOF], &mut obs).unwrap();
    assert!(s.info.unstable && s.terminated && !s.info.final_step);
    assert_eq!(s.reward, -30.0);
    assert!(obs.iter().all(|x| x.is_finite()));
    assert!(
        e.step(&[0.0; NUM_DOF], &mut obs).is_err(),
        "the episode is over"
    );
}

/// The weight scale of the Table 5 black-box configs (`configs/table5/bbrl_trpl.toml`),
/// read from the file so that this test follows the shipped default.
fn table5_weight_scale() -> f64 {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../configs/table5/bbrl_trpl.toml"
    );
    let text = std::fs::read_to_string(path).expect("the Table 5 config");
    text.lines()
        .find_map(|l| l.trim().strip_prefix("weight_scale = "))
        .expect("a weight_scale row")
        .parse()
        .expect("a number")
}

/// Median return of throws released at 0.5 s whose 14 weights are drawn like the initial
/// policy's samples (standard normal, times the primitive's weight scale `scale`).
fn median_throw_return(scale: f64, n: usize) -> f64 {
    let c = config(BeerPongForm::Episodic);
    let bb_cfg = BeerPong::default_black_box(&c);
    let bb_cfg = envs::BlackBoxConfig {
        mp: bb_cfg.mp.clone().with_weight_scale(scale),
        ..bb_cfg
    };
    let bb: BlackBox<BeerPong> = BlackBox::new("beer_pong_bb", &c, bb_cfg, 1).expect("bb");
    let seeds: Vec<u64> = (0..n as u64).collect();
    let contexts = bb.sample_contexts(&seeds).unwrap();
    // A fixed, portable pseudo-normal stream (sum of 12 uniforms − 6) from SplitMix64.
    let mut state = 0x5EED_u64;
    let mut uniform = move || {
        state = envs::rng::derive_seed(state, 1);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let jobs: Vec<EpisodeJob> = contexts
        .into_iter()
        .enumerate()
        .map(|(k, context)| {
            let mut params = vec![0.5];
            params.extend((0..14).map(|_| (0..12).map(|_| uniform()).sum::<f64>() - 6.0));
            EpisodeJob {
                seed: k as u64,
                context,
                params,
            }
        })
        .collect();
    let mut returns: Vec<f64> = bb
        .run_episodes(&jobs)
        .unwrap()
        .iter()
        .map(|o| o.ret)
        .collect();
    returns.sort_by(f64::total_cmp);
    returns[n / 2]
}

/// The cause of the flat Table 5 row: with the literal weight scale 1, the initial
/// policy's throws (weights ~ N(0, 1) rad) whip the ball at up to ~17 m/s, often backwards
/// over the robot, and the squared distance penalties make a typical throw far worse
/// than dropping the ball with the −30 early-release penalty; the policy then learns to
/// release early and not to throw. With the shipped scale a typical exploratory throw
/// beats the drop, so there is something to learn from.
#[test]
fn at_the_shipped_weight_scale_an_exploratory_throw_beats_dropping_the_ball() {
    let bb = black_box();
    let cup = [0.0, -2.65];
    // The initial mean policy: zero parameters, released at 0 s, the ball falls to the
    // floor beside the robot.
    let drop = bb
        .run_episodes(&[EpisodeJob {
            seed: 0,
            context: cup.to_vec(),
            params: vec![0.0; 15],
        }])
        .unwrap()
        .remove(0);
    assert_eq!(metric(&drop.metrics, "table_contact_first"), 0.0);
    assert!((-60.0..-40.0).contains(&drop.ret), "drop {}", drop.ret);
    let scale = table5_weight_scale();
    let shipped = median_throw_return(scale, 48);
    let literal = median_throw_return(1.0, 48);
    eprintln!(
        "drop {:.1}; median throw at scale {scale}: {shipped:.1}, at scale 1: {literal:.1}",
        drop.ret
    );
    assert!(
        shipped > drop.ret + 5.0,
        "scale {scale}: median throw {shipped} vs drop {}",
        drop.ret
    );
    assert!(
        literal < drop.ret - 20.0,
        "scale 1: median throw {literal} vs drop {}",
        drop.ret
    );
}
