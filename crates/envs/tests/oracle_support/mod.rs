//! The scripted controllers' shared parts: the observation view, the steering laws, the
//! grasp and carry phases, the seeded episodes and the golden hash of each oracle's
//! per-seed traces.

mod golden;

use envs::Env;
use envs::tasks::metaworld::{MAX_STEPS, MetaWorld, MetaWorldConfig, MetaWorldTask, OBS_DIM};

/// Successes needed out of [`EPISODES`].
pub const MIN_SUCCESSES: usize = 8;
/// Seeded episodes per task.
pub const EPISODES: u64 = 10;
/// Proportional gain from a position error (m) to the action (1 = 1 cm per step).
pub const GAIN: f64 = 25.0;

/// The observation's parts.
pub struct View<'a>(pub &'a [f64]);

impl View<'_> {
    pub fn obj(&self) -> [f64; 3] {
        [self.0[4], self.0[5], self.0[6]]
    }
    pub fn goal(&self) -> [f64; 3] {
        [self.0[36], self.0[37], self.0[38]]
    }
}

pub fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

pub fn xy_dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// The unit tangent in xy of the circle about `center` through `p` (z 0): counter-clockwise
/// seen from above if `ccw`, else clockwise.
pub fn tangent(p: [f64; 3], center: &[f64], ccw: bool) -> [f64; 3] {
    let r = [p[0] - center[0], p[1] - center[1]];
    let len = (r[0] * r[0] + r[1] * r[1]).sqrt();
    if ccw {
        [-r[1] / len, r[0] / len, 0.0]
    } else {
        [r[1] / len, -r[0] / len, 0.0]
    }
}

/// Action that moves `from` towards `to`, with the gripper command `grip`.
pub fn toward(from: [f64; 3], to: [f64; 3], grip: f64) -> [f64; 4] {
    let e = sub(to, from);
    [
        (GAIN * e[0]).clamp(-1.0, 1.0),
        (GAIN * e[1]).clamp(-1.0, 1.0),
        (GAIN * e[2]).clamp(-1.0, 1.0),
        grip,
    ]
}

/// A controller's memory across the steps of one episode.
#[derive(Default)]
pub struct Memory {
    pub phase: usize,
    pub count: usize,
    /// An offset fixed once (e.g. hand − peg head after the grasp).
    pub offset: [f64; 3],
}

/// Through `points` in turn (phase k heads for `points[k].0` until within `points[k].1` of
/// it), then on to `last`, all from `from` with the gripper command `grip`.
pub fn waypoints(
    from: [f64; 3],
    points: &[([f64; 3], f64)],
    last: [f64; 3],
    grip: f64,
    m: &mut Memory,
) -> [f64; 4] {
    if let Some(&(p, tol)) = points.get(m.phase) {
        if norm(sub(from, p)) < tol {
            m.phase += 1;
        }
        return toward(from, p, grip);
    }
    toward(from, last, grip)
}

/// Phases 0 and 1 of a move from above: over `above` until the TCP is within `tol` of `at`
/// in xy, then down to `at` until within `tol` in z, with the gripper command `grip`;
/// `None` from phase 2 on.
pub fn from_above(
    tcp: [f64; 3],
    above: [f64; 3],
    at: [f64; 3],
    tol: f64,
    grip: f64,
    m: &mut Memory,
) -> Option<[f64; 4]> {
    match m.phase {
        0 => {
            if xy_dist(tcp, at) < tol {
                m.phase = 1;
            }
            Some(toward(tcp, above, grip))
        }
        1 => {
            if (tcp[2] - at[2]).abs() < tol {
                m.phase = 2;
            }
            Some(toward(tcp, at, grip))
        }
        _ => None,
    }
}

/// A grasp from above: where the fingers close and the point they come down from (m),
/// the tolerance of the approach and the descent (m), how many steps they close for, and
/// what to keep in [`Memory::offset`] once closed.
pub struct Grasp {
    pub at: [f64; 3],
    pub above: [f64; 3],
    pub tol: f64,
    pub close_steps: usize,
    pub keep: Option<[f64; 3]>,
}

impl Grasp {
    /// Closing at `at`, coming down from `height` above it, tolerance 8 mm, nothing kept.
    pub fn over(at: [f64; 3], height: f64, close_steps: usize) -> Self {
        Self {
            at,
            above: add(at, [0.0, 0.0, height]),
            tol: 0.008,
            close_steps,
            keep: None,
        }
    }

    /// Phases 0 to 2: [`from_above`] with the fingers open, then closing at the grasp point
    /// for `close_steps` steps (phase 3 starts with `keep` in the memory's offset); `None`
    /// from phase 3 on.
    pub fn step(&self, tcp: [f64; 3], m: &mut Memory) -> Option<[f64; 4]> {
        if let Some(a) = from_above(tcp, self.above, self.at, self.tol, -1.0, m) {
            return Some(a);
        }
        if m.phase != 2 {
            return None;
        }
        m.count += 1;
        if m.count > self.close_steps {
            m.phase = 3;
            if let Some(keep) = self.keep {
                m.offset = keep;
            }
        }
        Some(toward(tcp, self.at, 1.0))
    }
}

/// Phases 3 and on of a carry with closed fingers: straight up towards `height` until
/// `risen`, then to `via` until within `via_tol` of it (in xy only if `via_xy`), then to
/// `dest`.
pub struct Carry {
    pub height: f64,
    pub risen: bool,
    pub via: [f64; 3],
    pub via_tol: f64,
    pub via_xy: bool,
    pub dest: [f64; 3],
}

impl Carry {
    pub fn step(&self, tcp: [f64; 3], m: &mut Memory) -> [f64; 4] {
        match m.phase {
            3 => {
                if self.risen {
                    m.phase = 4;
                }
                toward(tcp, [tcp[0], tcp[1], self.height], 1.0)
            }
            4 => {
                let d = if self.via_xy {
                    xy_dist(tcp, self.via)
                } else {
                    norm(sub(tcp, self.via))
                };
                if d < self.via_tol {
                    m.phase = 5;
                }
                toward(tcp, self.via, 1.0)
            }
            _ => toward(tcp, self.dest, 1.0),
        }
    }
}

pub type Controller = fn(&MetaWorld, &[f64], &mut Memory) -> [f64; 4];

/// 64-bit FNV-1a of floats written with 12 significant digits (a last-bit libm difference
/// leaves it unchanged).
pub struct TraceHash(pub u64);

impl TraceHash {
    pub fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    pub fn floats(&mut self, xs: &[f64]) {
        for x in xs {
            self.bytes(format!("{x:.11e};").as_bytes());
        }
    }
    pub fn flag(&mut self, x: bool) {
        self.bytes(if x { b"T;" } else { b"F;" });
    }
}

/// One oracle's seeded episodes: the number of successes, per episode the task's last
/// object-to-target distance and the hash of its trace (the reset observation, then per
/// step the action, observation, reward, reward terms and success).
pub struct Outcome {
    pub successes: usize,
    pub last: Vec<f64>,
    pub traces: Vec<u64>,
}

/// Runs the seeded episodes.
pub fn run(task: MetaWorldTask, controller: Controller) -> Outcome {
    let mut env = MetaWorld::new(&MetaWorldConfig::new(task), 0).expect("task builds");
    let mut obs = vec![0.0; OBS_DIM];
    let mut successes = 0;
    let mut last = Vec::new();
    let mut traces = Vec::new();
    for seed in 0..EPISODES {
        env.reset_with_seed(1000 + seed, &mut obs).expect("reset");
        let mut trace = TraceHash::new();
        trace.floats(&obs);
        let mut memory = Memory::default();
        let mut dist = f64::NAN;
        for _ in 0..MAX_STEPS {
            let action = controller(&env, &obs, &mut memory);
            let step = env.step(&action, &mut obs).expect("step");
            let ev = &step.info.eval;
            trace.floats(&action);
            trace.floats(&obs);
            trace.floats(&[
                step.reward,
                ev.obj_to_target,
                ev.tcp_to_obj,
                ev.grasp_reward,
                ev.in_place,
            ]);
            trace.flag(ev.success);
            trace.flag(step.info.unstable);
            dist = ev.obj_to_target;
            if ev.success {
                successes += 1;
                break;
            }
            if step.truncated {
                break;
            }
        }
        if std::env::var_os("MW_DEBUG").is_some() {
            eprintln!(
                "{task:?} seed {seed}: phase {} obj {:?} goal {:?} joint {:.3} tcp {:?} d {dist:.3}",
                memory.phase,
                &obs[4..7],
                &obs[36..39],
                env.object_joint(),
                env.tcp()
            );
        }
        last.push(dist);
        traces.push(trace.0);
    }
    Outcome {
        successes,
        last,
        traces,
    }
}

/// The hash of an oracle's per-seed trace hashes, in seed order.
pub fn traces_hash(traces: &[u64]) -> u64 {
    let mut h = TraceHash::new();
    for t in traces {
        h.bytes(format!("{t:016x};").as_bytes());
    }
    h.0
}

/// Runs a task's oracle: at least [`MIN_SUCCESSES`] successes, and the per-seed traces
/// hash to the task's golden value.
pub fn check(task: MetaWorldTask, controller: Controller) {
    let Outcome {
        successes: n,
        last,
        traces,
    } = run(task, controller);
    if std::env::var_os("MW_DEBUG").is_some() {
        eprintln!("{task:?}: {n} of {EPISODES} episodes succeeded");
    }
    assert!(
        n >= MIN_SUCCESSES,
        "{task:?}: {n} of {EPISODES} episodes succeeded; last object-to-target distances \
         {last:?}"
    );
    let got = traces_hash(&traces);
    println!("oracle {task:?} {got:#018x}");
    let want = golden::ORACLE_TRACES
        .iter()
        .find(|g| g.0 == task)
        .map(|g| g.1);
    assert_eq!(
        want,
        Some(got),
        "{task:?}: the oracle's traces changed (per seed {traces:016x?})"
    );
}
