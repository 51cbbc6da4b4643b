//! The step-based tasks' tracking controller and controlled state (what NDP acts
//! through): the controller is the black-box wrapper's, and the controlled state is each
//! copy's own.

use envs::tasks::reacher::Reacher;
use envs::{
    Controller, Env, EnvError, EpisodicTask, PdGains, StepOutcome, StepSpec, VecEnv, VecOf,
};

/// Two floating-point evaluations of the same PD formula agree to rounding.
const TOL: f64 = 1e-12;

#[test]
fn registered_step_tasks_expose_the_black_box_pd_controller() {
    for name in ["reacher5d_dense", "box_pushing_dense"] {
        let env = envs::make_vec_env(name, 2).unwrap();
        let bb = envs::default_black_box(&envs::default_config(name).unwrap());
        match env.controller() {
            Some(Controller::JointPd { gains }) => assert_eq!(gains, bb.gains, "{name}"),
            other => panic!("{name}: expected a joint PD controller, got {other:?}"),
        }
    }
}

#[test]
fn controlled_state_is_each_copys_current_state() {
    let cfg = Default::default();
    let mut v = VecOf::<Reacher>::new("reacher5d_dense", &cfg, 3).unwrap();
    let dof = v.controller().unwrap().num_dof();
    assert_eq!(dof, v.envs()[0].num_dof());
    let (n, od, ad) = (3, v.spec().obs_dim, v.spec().act_dim);
    let mut obs = vec![0.0; n * od];
    v.reset_all(5, &mut obs).unwrap();
    let mut fin = vec![0.0; n * od];
    let mut out = vec![StepOutcome::default(); n];
    let actions: Vec<f64> = (0..n * ad)
        .map(|i| ((i * 37) % 11) as f64 / 11.0 - 0.5)
        .collect();
    for _ in 0..3 {
        v.step_all(&actions, &mut obs, &mut fin, &mut out).unwrap();
    }
    let mut pos = vec![0.0; n * dof];
    let mut vel = vec![0.0; n * dof];
    v.controlled_state(&mut pos, &mut vel).unwrap();
    for (k, env) in v.envs().iter().enumerate() {
        let (mut p, mut q) = (vec![0.0; dof], vec![0.0; dof]);
        env.current_state(&mut p, &mut q);
        assert_eq!(&pos[k * dof..(k + 1) * dof], &p[..], "copy {k} positions");
        assert_eq!(&vel[k * dof..(k + 1) * dof], &q[..], "copy {k} velocities");
    }
    // Stepping moved the joints, so the state is not the reset state of every copy.
    assert!(vel.iter().any(|x| x.abs() > 1e-6), "velocities {vel:?}");
    // Wrong buffer lengths are a typed error.
    let err = v.controlled_state(&mut pos[..1], &mut vel).unwrap_err();
    assert!(matches!(err, EnvError::Shape { .. }), "{err:?}");
}

#[test]
fn joint_pd_controller_equals_the_tasks_track() {
    let cfg = Default::default();
    let r = Reacher::new(&cfg, 0).unwrap();
    let gains = PdGains {
        p: vec![1.0, 2.0, 0.5, 3.0, 1.5],
        d: vec![0.1, 0.2, 0.05, 0.3, 0.0],
    };
    let c = Controller::JointPd {
        gains: gains.clone(),
    };
    let f = |i: usize, s: f64| ((i * 7919) % 17) as f64 / 17.0 * s - 0.5 * s;
    let mut worst = 0.0f64;
    for trial in 0..20 {
        let dp: Vec<f64> = (0..5).map(|i| f(i + trial, 2.0)).collect();
        let dv: Vec<f64> = (0..5).map(|i| f(i + 3 * trial + 1, 4.0)).collect();
        let p: Vec<f64> = (0..5).map(|i| f(i + 5 * trial + 2, 1.0)).collect();
        let v: Vec<f64> = (0..5).map(|i| f(i + 7 * trial + 3, 3.0)).collect();
        let (mut a, mut b) = (vec![0.0; 5], vec![0.0; 5]);
        c.apply(&dp, &dv, &p, &v, &mut a);
        r.track(&gains, &dp, &dv, &p, &v, &mut b);
        for (x, y) in a.iter().zip(&b) {
            assert!(x.abs() <= 1.0);
            worst = worst.max((x - y).abs());
        }
    }
    assert!(worst < TOL, "largest difference {worst:e}");
}

#[test]
fn end_effector_controller_is_a_clipped_proportional_step() {
    let c = Controller::EndEffectorDelta {
        dof: 3,
        gain: 10.0,
        pass_through: 0,
    };
    let mut a = vec![0.0; 3];
    c.apply(
        &[0.05, -0.2, 0.0],
        &[9.0; 3],
        &[0.0, 0.0, 0.01],
        &[0.0; 3],
        &mut a,
    );
    let expect = [0.5, -1.0, -0.1];
    for (x, y) in a.iter().zip(expect) {
        assert!((x - y).abs() < TOL, "{a:?} vs {expect:?}");
    }
}

/// The last `pass_through` entries act with their desired value (clipped), whatever the
/// measured state; the others stay proportional steps. Left out of a config, the count
/// is 0.
#[test]
fn pass_through_entries_act_with_their_desired_value() {
    let c = Controller::EndEffectorDelta {
        dof: 4,
        gain: 10.0,
        pass_through: 1,
    };
    let (des, pos) = ([0.05, -0.2, 0.0, 0.7], [0.0, 0.0, 0.01, 0.3]);
    let mut a = vec![0.0; 4];
    c.apply(&des, &[9.0; 4], &pos, &[5.0; 4], &mut a);
    let expect = [0.5, -1.0, -0.1, 0.7];
    for (x, y) in a.iter().zip(expect) {
        assert!((x - y).abs() < TOL, "{a:?} vs {expect:?}");
    }
    c.apply(&[0.0, 0.0, 0.0, -3.0], &[0.0; 4], &pos, &[0.0; 4], &mut a);
    assert_eq!(a[3], -1.0, "a pass-through command is clipped too");
    assert_eq!(
        (0..4).map(|i| c.passes_through(i)).collect::<Vec<_>>(),
        [false, false, false, true]
    );
    assert_eq!((c.gains_of(3), c.feedback_of(3)), ((1.0, 0.0), 0.0));
    assert_eq!((c.gains_of(0), c.feedback_of(0)), ((10.0, 0.0), 1.0));
    let parsed: Controller =
        serde_json::from_str(r#"{"end_effector_delta": {"dof": 3, "gain": 2.0}}"#).unwrap();
    assert_eq!(
        parsed,
        Controller::EndEffectorDelta {
            dof: 3,
            gain: 2.0,
            pass_through: 0
        }
    );
}

/// A step-based task that does not say how it is controlled.
struct Plain(StepSpec);

impl VecEnv for Plain {
    fn spec(&self) -> &StepSpec {
        &self.0
    }
    fn num_envs(&self) -> usize {
        1
    }
    fn reset_all(&mut self, _seed: u64, _obs: &mut [f64]) -> Result<(), EnvError> {
        Ok(())
    }
    fn step_all(
        &mut self,
        _actions: &[f64],
        _obs: &mut [f64],
        _final_obs: &mut [f64],
        _out: &mut [StepOutcome],
    ) -> Result<(), EnvError> {
        Ok(())
    }
}

#[test]
fn a_task_without_a_controller_says_so() {
    let p = Plain(StepSpec {
        name: "plain".into(),
        obs_dim: 1,
        act_dim: 1,
        max_steps: 1,
        dt: 0.1,
    });
    assert!(p.controller().is_none());
    let err = p.controlled_state(&mut [0.0], &mut [0.0]).unwrap_err();
    assert!(matches!(err, EnvError::WrongTaskKind { .. }), "{err:?}");
}
