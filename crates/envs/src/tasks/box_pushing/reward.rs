//! Box-pushing rewards as pure functions of a state snapshot.
//!
//! Per step, from the post-step state (`envs.md`, "Box pushing"):
//!
//! - joint-limit error `err = Σ(q − q_max)₊ + Σ(q_min − q)₊ + Σ(|q̇| − q̇_max)₊`;
//! - rod distance `rod = 2 · clip(‖box − rod tip‖, 0.05, 100)`;
//! - rod inclination `rod_rot = d(rod, (0, 1, 0, 0))/π` if it exceeds π/4, else 0;
//! - energy `5·10⁻⁴ Σ τᵢ²` with `τ = 10 · clip(a, −1, 1)` (the gravity term excluded);
//!
//! `r_common = −err − rod − rod_rot − energy`, and then
//!
//! - dense: `r = r_common − 3.5 ‖box − target‖ − d(box, target)/π` every step;
//! - temporal sparse: `r_common`, plus at `t = T` `−350 ‖box − target‖ − 100 d/π`;
//! - temporal–spatial sparse: `r_common`, plus at `t = T` and only if the distance is
//!   below 0.1 m: `300 + clip(−1050 dist, −100, 0) + clip(−150 d/π, −100, 0)`.
//!
//! `d(p, q) = 2 arccos |p · q|` is the rotation angle between two quaternions. Every
//! constant lives in [`BoxPushingCoeffs`]; the presets are the paper-era code (default),
//! the appendix as printed, and the later `fancy-gym==0.3.0` sparse rewards.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::math::{dist3, rotation_distance};

/// Upper joint limits of the Franka Panda used by the penalty (rad).
pub const Q_MAX: [f64; 7] = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
/// Lower joint limits of the Franka Panda used by the penalty (rad).
pub const Q_MIN: [f64; 7] = [
    -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
];
/// Joint speed limits used by the penalty (rad/s).
pub const QD_MAX: [f64; 7] = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];
/// The rod orientation the inclination term measures against: pointing down.
pub const DESIRED_ROD_QUAT: [f64; 4] = [0.0, 1.0, 0.0, 0.0];

/// Which of the three box-pushing rewards.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoxPushingReward {
    /// Goal distance every step.
    Dense,
    /// Goal distance at the last step only.
    TemporalSparse,
    /// Goal distance at the last step, and only when the box is near the target.
    TemporalSpatialSparse,
}

/// The named coefficient sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoxPushingPreset {
    /// The code that produced the paper's curves (the default).
    #[default]
    Paper,
    /// The appendix's formulas as printed (section B.1).
    Appendix,
    /// The later `fancy-gym==0.3.0` sparse rewards (energy 0.02, and for temporal sparse
    /// a final `−50 ‖q̇‖`); dense is the same as [`BoxPushingPreset::Paper`].
    FancyGym03,
}

/// How the joint-limit error is measured.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointLimitForm {
    /// The code: `Σ(q − q_max)₊ + Σ(q_min − q)₊ + Σ(|q̇| − q̇_max)₊`.
    Asymmetric,
    /// The appendix: `Σ(|q| − q_b)₊ + Σ(|q̇| − q̇_max)₊`, reading the symmetric bound
    /// `q_b` as the larger magnitude of the two limits of each joint.
    Symmetric,
}

/// How the rod-inclination term is measured from `d = d(rod, (0, 1, 0, 0))`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RodRotationForm {
    /// The code: `d/π` if `d > threshold` (π/4), else 0.
    Threshold {
        /// Angle above which the term applies (rad).
        threshold: f64,
    },
    /// The appendix: `clip(d/π, lo, hi)` (it prints `clip((2/π) arccos|h·h₀|, 0.25, 2)`,
    /// and `(2/π) arccos|h·h₀| = d/π`).
    Clipped {
        /// Lower clip.
        lo: f64,
        /// Upper clip.
        hi: f64,
    },
}

/// Every constant of the three box-pushing rewards. Distances in metres, angles in
/// radians; "rot" coefficients multiply `d/π`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxPushingCoeffs {
    /// Form of the joint-limit error.
    pub joint_limits: JointLimitForm,
    /// Weight of the rod–box distance.
    pub rod_weight: f64,
    /// Lower clip of the rod–box distance (m): no gradient once the rod is in the box.
    pub rod_clip_lo: f64,
    /// Upper clip of the rod–box distance (m).
    pub rod_clip_hi: f64,
    /// Form of the rod-inclination term.
    pub rod_rotation: RodRotationForm,
    /// Weight of `Σ τ²` (τ = 10 · clipped action, N·m).
    pub energy: f64,
    /// Dense: weight of the box–target distance.
    pub dense_pos: f64,
    /// Dense: weight of `d(box, target)/π`.
    pub dense_rot: f64,
    /// Temporal sparse, last step: weight of the box–target distance.
    pub final_pos: f64,
    /// Temporal sparse, last step: weight of `d(box, target)/π`.
    pub final_rot: f64,
    /// Temporal sparse, last step: weight of `‖q̇‖` (0 in the paper-era code).
    pub final_qvel: f64,
    /// Temporal–spatial sparse: the last-step terms apply below this distance (m).
    pub spatial_threshold: f64,
    /// Temporal–spatial sparse: the bonus once below the threshold.
    pub spatial_bonus: f64,
    /// Temporal–spatial sparse: weight of the box–target distance.
    pub spatial_pos: f64,
    /// Temporal–spatial sparse: the distance term is clipped to `[−spatial_pos_clip, 0]`.
    pub spatial_pos_clip: f64,
    /// Temporal–spatial sparse: weight of `d(box, target)/π`.
    pub spatial_rot: f64,
    /// Temporal–spatial sparse: the rotation term is clipped to `[−spatial_rot_clip, 0]`.
    pub spatial_rot_clip: f64,
    /// The reward of a step whose simulation became unstable (replaces every term).
    pub unstable_reward: f64,
}

impl BoxPushingCoeffs {
    /// The paper-era code (fancy_gym as of 2022), for every reward variant.
    pub fn paper() -> Self {
        Self {
            joint_limits: JointLimitForm::Asymmetric,
            rod_weight: 2.0,
            rod_clip_lo: 0.05,
            rod_clip_hi: 100.0,
            rod_rotation: RodRotationForm::Threshold {
                threshold: PI / 4.0,
            },
            energy: 5e-4,
            dense_pos: 3.5,
            dense_rot: 1.0,
            final_pos: 350.0,
            final_rot: 100.0,
            final_qvel: 0.0,
            spatial_threshold: 0.1,
            spatial_bonus: 300.0,
            spatial_pos: 1050.0,
            spatial_pos_clip: 100.0,
            spatial_rot: 150.0,
            spatial_rot_clip: 100.0,
            unstable_reward: -50.0,
        }
    }

    /// The appendix as printed: rod term ×1 clipped to [0.05, 10], the rod inclination
    /// clipped to [0.25, 2], symmetric joint bounds, and the spatial-sparse rotation
    /// `15 R_rot = 7.5 d/π`. (Dense and temporal-sparse rotation weights agree with the
    /// code: `2 R_rot = d/π`, `200 R_rot = 100 d/π`.)
    pub fn appendix() -> Self {
        Self {
            joint_limits: JointLimitForm::Symmetric,
            rod_weight: 1.0,
            rod_clip_hi: 10.0,
            rod_rotation: RodRotationForm::Clipped { lo: 0.25, hi: 2.0 },
            spatial_rot: 7.5,
            ..Self::paper()
        }
    }

    /// The `fancy-gym==0.3.0` coefficients for `reward`: both sparse variants use energy
    /// 0.02, temporal sparse adds `−50 ‖q̇‖` at the last step; dense is unchanged.
    pub fn fancy_gym_0_3(reward: BoxPushingReward) -> Self {
        match reward {
            BoxPushingReward::Dense => Self::paper(),
            BoxPushingReward::TemporalSparse => Self {
                energy: 0.02,
                final_qvel: 50.0,
                ..Self::paper()
            },
            BoxPushingReward::TemporalSpatialSparse => Self {
                energy: 0.02,
                ..Self::paper()
            },
        }
    }

    /// The coefficients of a named preset for one reward variant.
    pub fn preset(preset: BoxPushingPreset, reward: BoxPushingReward) -> Self {
        match preset {
            BoxPushingPreset::Paper => Self::paper(),
            BoxPushingPreset::Appendix => Self::appendix(),
            BoxPushingPreset::FancyGym03 => Self::fancy_gym_0_3(reward),
        }
    }
}

impl Default for BoxPushingCoeffs {
    fn default() -> Self {
        Self::paper()
    }
}

/// What the reward reads after a control step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BoxPushingState {
    /// Box position (m).
    pub box_pos: [f64; 3],
    /// Box orientation `[w, x, y, z]`.
    pub box_quat: [f64; 4],
    /// Target position (m).
    pub target_pos: [f64; 3],
    /// Target orientation `[w, x, y, z]`.
    pub target_quat: [f64; 4],
    /// Position of the rod tip site (m).
    pub rod_tip_pos: [f64; 3],
    /// Orientation of the `push_rod` body.
    pub rod_quat: [f64; 4],
    /// Arm joint positions (rad).
    pub qpos: [f64; 7],
    /// Arm joint velocities (rad/s).
    pub qvel: [f64; 7],
    /// The policy's torque `10 · clip(a, −1, 1)` (N·m), without gravity compensation.
    pub torque: [f64; 7],
}

/// The individual reward terms of one step (each as it enters the sum, i.e. penalties
/// are negative) and their total.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct BoxPushingTerms {
    /// `−err(q, q̇)`.
    pub joint_limit: f64,
    /// `−rod_weight · clip(‖box − rod tip‖)`.
    pub rod: f64,
    /// `−rod_rot`.
    pub rod_rotation: f64,
    /// `−energy · Σ τ²`.
    pub energy: f64,
    /// The goal-position term (dense every step, sparse variants at the last step).
    pub goal_pos: f64,
    /// The goal-rotation term.
    pub goal_rot: f64,
    /// Temporal sparse: `−final_qvel ‖q̇‖`; temporal–spatial sparse: the bonus.
    pub extra: f64,
    /// Sum of all terms.
    pub total: f64,
}

/// The joint-limit error `err(q, q̇) ≥ 0`.
pub fn joint_limit_error(qpos: &[f64; 7], qvel: &[f64; 7], form: JointLimitForm) -> f64 {
    let mut err = 0.0;
    for i in 0..7 {
        match form {
            JointLimitForm::Asymmetric => {
                err += (qpos[i] - Q_MAX[i]).max(0.0) + (Q_MIN[i] - qpos[i]).max(0.0);
            }
            JointLimitForm::Symmetric => {
                let bound = Q_MAX[i].abs().max(Q_MIN[i].abs());
                err += (qpos[i].abs() - bound).max(0.0);
            }
        }
        err += (qvel[i].abs() - QD_MAX[i]).max(0.0);
    }
    err
}

/// The rod-inclination penalty (≥ 0) for a rod orientation.
pub fn rod_rotation_penalty(rod_quat: [f64; 4], form: RodRotationForm) -> f64 {
    let angle = rotation_distance(rod_quat, DESIRED_ROD_QUAT);
    match form {
        RodRotationForm::Threshold { threshold } => {
            if angle > threshold {
                angle / PI
            } else {
                0.0
            }
        }
        RodRotationForm::Clipped { lo, hi } => (angle / PI).clamp(lo, hi),
    }
}

/// The success criterion: box within 5 cm and 0.5 rad of the target.
pub fn is_success(state: &BoxPushingState) -> bool {
    dist3(state.box_pos, state.target_pos) < SUCCESS_DIST
        && rotation_distance(state.box_quat, state.target_quat) < SUCCESS_ROT
}

/// Position tolerance of the success check (m).
pub const SUCCESS_DIST: f64 = 0.05;
/// Orientation tolerance of the success check (rad).
pub const SUCCESS_ROT: f64 = 0.5;

/// The reward of one (stable) control step; `last_step` is `t = T`.
pub fn reward(
    state: &BoxPushingState,
    last_step: bool,
    variant: BoxPushingReward,
    c: &BoxPushingCoeffs,
) -> BoxPushingTerms {
    let mut t = BoxPushingTerms {
        joint_limit: -joint_limit_error(&state.qpos, &state.qvel, c.joint_limits),
        rod: -c.rod_weight
            * dist3(state.box_pos, state.rod_tip_pos).clamp(c.rod_clip_lo, c.rod_clip_hi),
        rod_rotation: -rod_rotation_penalty(state.rod_quat, c.rod_rotation),
        energy: -c.energy * state.torque.iter().map(|x| x * x).sum::<f64>(),
        ..BoxPushingTerms::default()
    };
    let dist = dist3(state.box_pos, state.target_pos);
    let rot = rotation_distance(state.box_quat, state.target_quat) / PI;
    match variant {
        BoxPushingReward::Dense => {
            t.goal_pos = -c.dense_pos * dist;
            t.goal_rot = -c.dense_rot * rot;
        }
        BoxPushingReward::TemporalSparse if last_step => {
            t.goal_pos = -c.final_pos * dist;
            t.goal_rot = -c.final_rot * rot;
            t.extra = -c.final_qvel * state.qvel.iter().map(|x| x * x).sum::<f64>().sqrt();
        }
        BoxPushingReward::TemporalSpatialSparse if last_step && dist < c.spatial_threshold => {
            t.extra = c.spatial_bonus;
            t.goal_pos = (-c.spatial_pos * dist).clamp(-c.spatial_pos_clip, 0.0);
            t.goal_rot = (-c.spatial_rot * rot).clamp(-c.spatial_rot_clip, 0.0);
        }
        _ => {}
    }
    t.total = t.joint_limit + t.rod + t.rod_rotation + t.energy + t.goal_pos + t.goal_rot + t.extra;
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tolerance for sums of a handful of terms computed by hand.
    const TOL: f64 = 1e-9;

    fn yaw(angle: f64) -> [f64; 4] {
        [(angle / 2.0).cos(), 0.0, 0.0, (angle / 2.0).sin()]
    }

    /// Box 0.3 m from the target and rotated by π/2 against it (d/π = 0.5), rod tip 0.2 m
    /// above the box, rod upright, joints inside their limits, τ = (10, 0, …):
    /// r_common = −2 · 0.2 − 5e-4 · 100 = −0.45.
    fn state() -> BoxPushingState {
        BoxPushingState {
            box_pos: [0.4, 0.3, -0.01],
            box_quat: [1.0, 0.0, 0.0, 0.0],
            target_pos: [0.4, 0.0, -0.01],
            target_quat: yaw(PI / 2.0),
            rod_tip_pos: [0.4, 0.3, 0.19],
            rod_quat: DESIRED_ROD_QUAT,
            qpos: [0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0],
            qvel: [0.0; 7],
            torque: [10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        }
    }

    fn check(got: f64, want: f64, what: &str) {
        assert!(
            (got - want).abs() < TOL,
            "{what}: got {got}, want {want}, error {}",
            (got - want).abs()
        );
    }

    #[test]
    fn common_terms_by_hand() {
        let t = reward(
            &state(),
            false,
            BoxPushingReward::TemporalSparse,
            &BoxPushingCoeffs::paper(),
        );
        check(t.rod, -0.4, "rod");
        check(t.energy, -0.05, "energy");
        check(t.joint_limit, 0.0, "joint limit");
        check(t.rod_rotation, 0.0, "rod rotation");
        check(t.total, -0.45, "total");
    }

    #[test]
    fn dense_every_step() {
        let c = BoxPushingCoeffs::paper();
        // −0.45 − 3.5 · 0.3 − 0.5 = −2.0, the same at t < T and t = T.
        for last in [false, true] {
            let t = reward(&state(), last, BoxPushingReward::Dense, &c);
            check(t.goal_pos, -1.05, "goal position");
            check(t.goal_rot, -0.5, "goal rotation");
            check(t.total, -2.0, "dense total");
        }
    }

    #[test]
    fn temporal_sparse_before_and_at_the_end() {
        let c = BoxPushingCoeffs::paper();
        check(
            reward(&state(), false, BoxPushingReward::TemporalSparse, &c).total,
            -0.45,
            "t < T",
        );
        // −0.45 − 350 · 0.3 − 100 · 0.5 = −155.45.
        check(
            reward(&state(), true, BoxPushingReward::TemporalSparse, &c).total,
            -155.45,
            "t = T",
        );
    }

    #[test]
    fn temporal_spatial_sparse_branches() {
        let c = BoxPushingCoeffs::paper();
        let v = BoxPushingReward::TemporalSpatialSparse;
        // Far from the target: only the common terms, also at t = T.
        check(reward(&state(), false, v, &c).total, -0.45, "far, t < T");
        check(reward(&state(), true, v, &c).total, -0.45, "far, t = T");
        // 0.05 m away: −0.45 + 300 − 1050 · 0.05 − 150 · 0.5 = 172.05 at t = T only.
        let mut near = state();
        near.target_pos = [0.4, 0.25, -0.01];
        check(reward(&near, false, v, &c).total, -0.45, "near, t < T");
        check(reward(&near, true, v, &c).total, 172.05, "near, t = T");
        // 0.099 m and 0.9π: both terms hit their −100 clips: −0.45 + 300 − 200 = 99.55.
        let mut clipped = state();
        clipped.target_pos = [0.4, 0.201, -0.01];
        clipped.target_quat = yaw(0.9 * PI);
        let t = reward(&clipped, true, v, &c);
        check(t.goal_pos, -100.0, "clipped position term");
        check(t.goal_rot, -100.0, "clipped rotation term");
        check(t.total, 99.55, "clipped total");
    }

    #[test]
    fn rod_inclination_threshold_and_distance_clip() {
        let c = BoxPushingCoeffs::paper();
        let mut s = state();
        // A tilt of 1.0 rad (> π/4) costs 1/π; 0.6 rad (< π/4) costs nothing.
        s.rod_quat = [0.0, 0.5f64.cos(), 0.5f64.sin(), 0.0];
        check(
            reward(&s, false, BoxPushingReward::TemporalSparse, &c).rod_rotation,
            -1.0 / PI,
            "tilt 1.0",
        );
        s.rod_quat = [0.0, 0.3f64.cos(), 0.3f64.sin(), 0.0];
        check(
            reward(&s, false, BoxPushingReward::TemporalSparse, &c).rod_rotation,
            0.0,
            "tilt 0.6",
        );
        // Rod tip at the box centre: the distance is clipped up to 0.05 → −0.1.
        s.rod_tip_pos = s.box_pos;
        check(
            reward(&s, false, BoxPushingReward::TemporalSparse, &c).rod,
            -0.1,
            "rod clip",
        );
    }

    #[test]
    fn joint_limit_error_both_forms() {
        let mut q = [0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0];
        let mut qd = [0.0; 7];
        q[3] = 0.0; // 0.0698 above q_max
        q[5] = -0.1; // 0.0825 below q_min
        qd[0] = 3.0; // 0.825 above q̇_max
        qd[6] = -3.0; // 0.39 above q̇_max in magnitude
        check(
            joint_limit_error(&q, &qd, JointLimitForm::Asymmetric),
            0.0698 + 0.0825 + 0.825 + 0.39,
            "asymmetric",
        );
        // Symmetric bounds 3.0718 and 3.7525 leave those positions alone.
        check(
            joint_limit_error(&q, &qd, JointLimitForm::Symmetric),
            0.825 + 0.39,
            "symmetric",
        );
        let mut s = state();
        s.qpos = q;
        s.qvel = qd;
        let t = reward(
            &s,
            false,
            BoxPushingReward::TemporalSparse,
            &BoxPushingCoeffs::paper(),
        );
        check(
            t.joint_limit,
            -(0.0698 + 0.0825 + 0.825 + 0.39),
            "reward term",
        );
    }

    #[test]
    fn presets_differ_where_documented() {
        // Appendix: rod ×1 (−0.2), upright rod clipped up to 0.25.
        let t = reward(
            &state(),
            false,
            BoxPushingReward::TemporalSparse,
            &BoxPushingCoeffs::appendix(),
        );
        check(t.rod, -0.2, "appendix rod");
        check(t.rod_rotation, -0.25, "appendix rod rotation");
        // Appendix spatial sparse rotation: 7.5 · 0.5 = 3.75.
        let mut near = state();
        near.target_pos = [0.4, 0.25, -0.01];
        let t = reward(
            &near,
            true,
            BoxPushingReward::TemporalSpatialSparse,
            &BoxPushingCoeffs::appendix(),
        );
        check(t.goal_rot, -3.75, "appendix spatial rotation");
        // fancy_gym 0.3.0 temporal sparse: energy 0.02 · 100 = 2 and −50 ‖q̇‖ at t = T.
        let c = BoxPushingCoeffs::fancy_gym_0_3(BoxPushingReward::TemporalSparse);
        let mut s = state();
        s.qvel = [0.3, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0];
        let t = reward(&s, true, BoxPushingReward::TemporalSparse, &c);
        check(t.energy, -2.0, "0.3.0 energy");
        check(t.extra, -25.0, "0.3.0 final joint speed");
        check(t.total, -0.4 - 2.0 - 105.0 - 50.0 - 25.0, "0.3.0 total");
        assert_eq!(
            BoxPushingCoeffs::fancy_gym_0_3(BoxPushingReward::Dense),
            BoxPushingCoeffs::paper()
        );
    }

    #[test]
    fn success_needs_position_and_orientation() {
        let mut s = state();
        s.box_pos = s.target_pos;
        s.box_quat = s.target_quat;
        assert!(is_success(&s));
        s.box_pos[0] += 0.049;
        assert!(is_success(&s));
        s.box_pos[0] += 0.002;
        assert!(!is_success(&s), "0.051 m away");
        s.box_pos = s.target_pos;
        s.box_quat = yaw(PI / 2.0 + 0.51);
        assert!(!is_success(&s), "0.51 rad off");
    }
}
