//! The shaping terms several Meta-World families share (tolerances of the object's and the
//! TCP's distances, caging, lift and press terms, funnels), pure functions of a
//! [`MwState`] and the episode's [`MwEpisode`].

use super::reward::{
    CagingDensity, CagingParams, CagingState, Sigmoid, gripper_caging_reward, hamacher_product,
    tolerance,
};
use super::types::{MwEpisode, MwState};
use crate::math::dist3;

pub(crate) fn add3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// Success radius of reach and push, and the radius of their in-place terms (m).
pub const TARGET_RADIUS: f64 = 0.05;

/// Success radius of pick-place and peg-insert-side (m).
pub const PLACE_SUCCESS_RADIUS: f64 = 0.07;

pub(crate) fn caging_state(s: &MwState, e: &MwEpisode) -> CagingState {
    CagingState {
        obj: s.obj,
        obj_init: e.obj_init,
        tcp: s.tcp,
        init_tcp: e.init_tcp,
        left_pad: s.left_pad,
        right_pad: s.right_pad,
        grip: s.grip,
    }
}

/// A long-tail tolerance of `d` with bounds (0, `radius`) and margin `margin`: the in-place
/// and reach term most rewards use.
pub(crate) fn long_tail(d: f64, radius: f64, margin: f64) -> f64 {
    tolerance(d, (0.0, radius), margin, Sigmoid::LongTail)
}

/// A tolerance of `d` with bounds (0, `radius`) whose margin is how far the value at reset,
/// `init`, lies beyond the radius, `|init − radius|` (the handle, window, dial and faucet
/// tasks' reach and in-place terms).
pub(crate) fn beyond_radius(d: f64, radius: f64, init: f64, sigmoid: Sigmoid) -> f64 {
    tolerance(d, (0.0, radius), (init - radius).abs(), sigmoid)
}

/// The object's distance to the goal and the place tasks' in-place term: a long tail in
/// (0, 0.05) with the object's distance to the goal at reset as the margin.
pub(crate) fn obj_in_place(s: &MwState, e: &MwEpisode) -> (f64, f64) {
    let obj_to_target = dist3(s.obj, e.target);
    let margin = dist3(e.obj_init, e.target);
    (
        obj_to_target,
        long_tail(obj_to_target, TARGET_RADIUS, margin),
    )
}

/// The shared caging reward of the main object with the task's constants `p`.
pub(crate) fn caging(s: &MwState, e: &MwEpisode, p: &CagingParams) -> f64 {
    gripper_caging_reward(p, &caging_state(s, e))
}

/// Whether the object counts as held and lifted: the TCP within `near` of it
/// (`tcp_to_obj < near`), the gripper open (> 0) and the height `z` more than `lift` (m)
/// above the object's start height. `z` is the object's z unless a task reads another
/// point or coordinate.
pub(crate) fn held_lifted(
    s: &MwState,
    e: &MwEpisode,
    tcp_to_obj: f64,
    near: f64,
    z: f64,
    lift: f64,
) -> bool {
    tcp_to_obj < near && s.gripper_opening > 0.0 && z - lift > e.obj_init[2]
}

/// The pick-and-lift reward skeleton: `H(grasped, in_place)`, plus `1 + bonus` while the
/// task's bonus applies (`Some`), replaced by 10 once `done`.
pub(crate) fn lift_reward(grasped: f64, in_place: f64, bonus: Option<f64>, done: bool) -> f64 {
    let mut reward = hamacher_product(grasped, in_place);
    if let Some(bonus) = bonus {
        reward += 1.0 + bonus;
    }
    if done {
        reward = 10.0;
    }
    reward
}

/// The press tasks' two terms: `near`, a long tail of the TCP's (pad's, shoulder's)
/// distance `tcp_to_obj` in (0, `near_radius`) with margin `near_margin`, and `pressed`, a
/// long tail of the button's (lock's) distance to the goal in (0, 0.005) with its `travel`
/// as the margin.
pub(crate) fn press_terms(
    tcp_to_obj: f64,
    near_radius: f64,
    near_margin: f64,
    obj_to_target: f64,
    travel: f64,
) -> (f64, f64) {
    (
        long_tail(tcp_to_obj, near_radius, near_margin),
        long_tail(obj_to_target, 0.005, travel),
    )
}

/// The distance from the hand's "shoulder" (hand + `offset`) to the object, scaled by
/// `scale`, now and at reset (from the TCP at reset to the object's point then,
/// `obj_at_reset`).
pub(crate) fn shoulder_dist(
    s: &MwState,
    e: &MwEpisode,
    offset: [f64; 3],
    obj_at_reset: [f64; 3],
    scale: [f64; 3],
) -> (f64, f64) {
    (
        scaled_dist(add3(s.hand, offset), s.obj, scale),
        scaled_dist(add3(e.init_tcp, offset), obj_at_reset, scale),
    )
}

/// The height a funnel round `center` wants the point `p` at: 0 within `threshold` (m) of
/// the funnel's axis in xy, `slope · ln(r − threshold) + base` outside.
pub(crate) fn funnel_floor(
    p: [f64; 3],
    center: [f64; 3],
    threshold: f64,
    slope: f64,
    base: f64,
) -> f64 {
    let radius = ((p[0] - center[0]).powi(2) + (p[1] - center[1]).powi(2)).sqrt();
    if radius <= threshold {
        0.0
    } else {
        slope * (radius - threshold).ln() + base
    }
}

/// 1 at or above `floor`; below it a long tail of the depth in (0, 0.01) with margin
/// `floor / 2` (door-open's and box-close's funnels).
pub(crate) fn above_floor(z: f64, floor: f64) -> f64 {
    if z >= floor {
        1.0
    } else {
        long_tail(floor - z, 0.01, floor / 2.0)
    }
}

/// How upright an object is: `max(1 − ‖q − reference‖ / tol, 0)` of its quaternion `q`.
pub(crate) fn upright(q: [f64; 4], reference: [f64; 4], tol: f64) -> f64 {
    let q_err = (0..4)
        .map(|k| (q[k] - reference[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    (1.0 - q_err / tol).max(0.0)
}

/// The tool tasks' caging of a handle along x of length `handle_length` (m): the caging
/// reward (object radius 0.015, pad threshold 0.02, xz threshold 0.01, `density`) of the
/// object's point whose x snaps to the hand's while within half the length; returns the
/// reward and that point.
pub(crate) fn handle_caging(
    s: &MwState,
    e: &MwEpisode,
    handle_length: f64,
    density: CagingDensity,
) -> (f64, [f64; 3]) {
    let mut handle = s.obj;
    if (s.obj[0] - s.hand[0]).abs() < handle_length / 2.0 {
        handle[0] = s.hand[0];
    }
    let grab = gripper_caging_reward(
        &CagingParams::new(0.015, 0.02, 0.01, density),
        &CagingState {
            obj: handle,
            ..caging_state(s, e)
        },
    );
    (grab, handle)
}

/// The tool tasks' in-place term: 0.1 once `lifted`, plus 0.9 · a long tail of the
/// distance `d` in (0, 0.02) with `margin`.
pub(crate) fn lifted_in_place(lifted: bool, d: f64, margin: f64) -> f64 {
    0.1 * f64::from(u8::from(lifted)) + 0.9 * long_tail(d, 0.02, margin)
}

/// The gripped reach of drawer-close and dial-turn: `H(reach, grip)` with reach a Gaussian
/// tolerance of `tcp_to_obj` in (0, 0.005) with margin `|init − 0.005|` and grip the
/// gripper command clipped to [0, 1].
pub(crate) fn gripped_reach(s: &MwState, tcp_to_obj: f64, init: f64) -> f64 {
    const REACH_RADIUS: f64 = 0.005;
    let reach = beyond_radius(tcp_to_obj, REACH_RADIUS, init, Sigmoid::Gaussian);
    hamacher_product(reach, s.grip.clamp(0.0, 1.0))
}

/// Push's, push-wall's and hand-insert's caging constants (high density).
pub(crate) const PUCK_CAGING: CagingParams =
    CagingParams::new(0.015, 0.05, 0.005, CagingDensity::High);

pub(crate) fn scaled_dist(a: [f64; 3], b: [f64; 3], scale: [f64; 3]) -> f64 {
    (0..3)
        .map(|k| ((a[k] - b[k]) * scale[k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The wall tasks' two in-place terms and the object's distance to the goal: `part1`
/// towards `midpoint` beside or above the wall (distances scaled by `scale`, margin from
/// the object's start), `part2` towards the goal (margin from the start), long tails in
/// (0, 0.05).
pub(crate) fn wall_terms(
    s: &MwState,
    e: &MwEpisode,
    midpoint: [f64; 3],
    scale: [f64; 3],
) -> (f64, f64, f64) {
    let part1 = long_tail(
        scaled_dist(s.obj, midpoint, scale),
        TARGET_RADIUS,
        scaled_dist(e.obj_init, midpoint, scale),
    );
    let (obj_to_target, part2) = obj_in_place(s, e);
    (part1, obj_to_target, part2)
}

/// The wall tasks' staged reward: `base`; while `near`, `base + 1 + 4 · part1`, once the
/// object is past the wall (y > 0.75) `base + 1 + 4 + 3 · part2` instead; 10 within 0.05
/// of the goal.
pub(crate) fn wall_reward(
    base: f64,
    near: bool,
    s: &MwState,
    part1: f64,
    part2: f64,
    obj_to_target: f64,
) -> f64 {
    let mut reward = base;
    if near {
        reward = base + 1.0 + 4.0 * part1;
        if s.obj[1] > 0.75 {
            reward = base + 1.0 + 4.0 + 3.0 * part2;
        }
    }
    if obj_to_target < TARGET_RADIUS {
        reward = 10.0;
    }
    reward
}

/// Handle-press's success and in-place radius (m, in z).
pub const HANDLE_RADIUS: f64 = 0.02;
