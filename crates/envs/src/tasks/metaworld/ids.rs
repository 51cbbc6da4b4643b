//! The element ids every Meta-World task's model is resolved to once, at construction:
//! the Sawyer base's bodies, sites and joints, and the observed objects and the object's
//! joint as the task's [`TaskSpec`] names them. Each id means the same for every task;
//! a family resolves its own further elements (see [`super::family::TaskModel`]). Also the
//! reads and writes of the object that the base and the families share.

use super::shaping::add3;
use super::types::{JointRef, PosSource, QuatSource, TaskSpec};
use crate::EnvError;
use crate::sim::Sim;

/// Resolved element ids of the Sawyer base and the task's observed objects.
#[derive(Clone, Copy, Debug)]
pub struct BaseIds {
    pub(super) mocap: usize,
    pub(super) hand: usize,
    pub(super) right_claw: usize,
    pub(super) left_claw: usize,
    pub(super) left_pad: usize,
    pub(super) right_pad: usize,
    pub(super) right_ee: usize,
    pub(super) left_ee: usize,
    pub(super) r_close_qpos: usize,
    pub(super) obj_pos: Resolved,
    pub(super) obj_quat: ResolvedQuat,
    /// qpos / qvel address of the object's joint ([`TaskSpec::obj_joint`]).
    pub(super) obj_qpos: usize,
    pub(super) obj_qvel: usize,
    /// The second object's position in the observation (11..14).
    pub(super) obj2_pos: Option<Resolved>,
    /// The second object's orientation in the observation (14..18).
    pub(super) obj2_quat: Option<ResolvedQuat>,
}

/// A [`PosSource`] with its element resolved.
#[derive(Clone, Copy, Debug)]
pub(super) enum Resolved {
    Body(usize, [f64; 3]),
    Geom(usize),
    Site(usize),
    SiteOffset(usize, [f64; 3]),
    BodyRim(usize, f64),
}

/// A [`QuatSource`] with its element resolved.
#[derive(Clone, Copy, Debug)]
pub(super) enum ResolvedQuat {
    GeomMat(usize),
    SiteMat(usize),
    BodyQuat(usize),
    Zero,
    Fixed([f64; 4]),
    BodyMat(usize),
}

fn resolve_pos(sim: &Sim, source: PosSource) -> Result<Resolved, EnvError> {
    Ok(match source {
        PosSource::Body(b, off) => Resolved::Body(sim.body_id(b)?, off),
        PosSource::Geom(g) => Resolved::Geom(sim.geom_id(g)?),
        PosSource::Site(s) => Resolved::Site(sim.site_id(s)?),
        PosSource::SiteOffset(s, off) => Resolved::SiteOffset(sim.site_id(s)?, off),
        PosSource::BodyRim(b, r) => Resolved::BodyRim(sim.body_id(b)?, r),
    })
}

fn resolve_quat(sim: &Sim, source: QuatSource) -> Result<ResolvedQuat, EnvError> {
    Ok(match source {
        QuatSource::GeomMat(g) => ResolvedQuat::GeomMat(sim.geom_id(g)?),
        QuatSource::SiteMat(s) => ResolvedQuat::SiteMat(sim.site_id(s)?),
        QuatSource::BodyQuat(b) => ResolvedQuat::BodyQuat(sim.body_id(b)?),
        QuatSource::Zero => ResolvedQuat::Zero,
        QuatSource::Fixed(q) => ResolvedQuat::Fixed(q),
        QuatSource::BodyMat(b) => ResolvedQuat::BodyMat(sim.body_id(b)?),
    })
}

/// The qpos and qvel addresses of a joint of `model` (the model file, for errors).
pub(crate) fn joint_adr(
    sim: &Sim,
    model: &str,
    joint: JointRef,
) -> Result<(usize, usize), EnvError> {
    let m = sim.model();
    match joint {
        JointRef::Named(name) => {
            let q = sim.joint_qpos_adr(name)?;
            let id = m
                .name_to_id(mujoco_rs::prelude::MjtObjBase::mjOBJ_JOINT, name)
                .unwrap_or(0);
            Ok((q, m.jnt_dofadr()[id] as usize))
        }
        JointRef::OfBody(body) => {
            let b = sim.body_id(body)?;
            let j = m.body_jntadr()[b];
            if j < 0 {
                return Err(EnvError::MissingElement {
                    model: model.to_string(),
                    kind: "joint of body",
                    name: body.to_string(),
                });
            }
            let j = j as usize;
            Ok((m.jnt_qposadr()[j] as usize, m.jnt_dofadr()[j] as usize))
        }
    }
}

/// The addresses of two slides `x`, `y` that must sit next to each other: the first's
/// (`what` names the check in the error).
pub(crate) fn slide_pair_adr(
    sim: &Sim,
    model: &str,
    [x, y]: [&'static str; 2],
    what: &'static str,
) -> Result<(usize, usize), EnvError> {
    let (qx, vx) = joint_adr(sim, model, JointRef::Named(x))?;
    let (qy, vy) = joint_adr(sim, model, JointRef::Named(y))?;
    if (qy, vy) != (qx + 1, vx + 1) {
        return Err(EnvError::ModelMismatch {
            model: model.to_string(),
            what,
            expected: qx + 1,
            got: qy,
        });
    }
    Ok((qx, vx))
}

/// Resolves the base's and the observed objects' ids of a task's model.
pub(super) fn resolve(sim: &Sim, tspec: &TaskSpec) -> Result<BaseIds, EnvError> {
    let model = sim.model();
    let mocap_body = sim.body_id("mocap")?;
    let mocap = model.body_mocapid()[mocap_body];
    if mocap < 0 {
        return Err(EnvError::MissingElement {
            model: tspec.model_file.to_string(),
            kind: "mocap body",
            name: "mocap".into(),
        });
    }
    let (obj_qpos, obj_qvel) = joint_adr(sim, tspec.model_file, tspec.obj_joint)?;
    Ok(BaseIds {
        mocap: mocap as usize,
        hand: sim.body_id("hand")?,
        right_claw: sim.body_id("rightclaw")?,
        left_claw: sim.body_id("leftclaw")?,
        left_pad: sim.body_id("leftpad")?,
        right_pad: sim.body_id("rightpad")?,
        right_ee: sim.site_id("rightEndEffector")?,
        left_ee: sim.site_id("leftEndEffector")?,
        r_close_qpos: sim.joint_qpos_adr("r_close")?,
        obj_pos: resolve_pos(sim, tspec.obj_pos)?,
        obj_quat: resolve_quat(sim, tspec.obj_quat)?,
        obj_qpos,
        obj_qvel,
        obj2_pos: tspec.obj2_pos.map(|p| resolve_pos(sim, p)).transpose()?,
        obj2_quat: tspec.obj2_quat.map(|q| resolve_quat(sim, q)).transpose()?,
    })
}

impl BaseIds {
    /// The tool centre point now: the midpoint of the end-effector sites (m).
    pub fn tcp(&self, sim: &Sim) -> [f64; 3] {
        let r = sim.site_pos(self.right_ee);
        let l = sim.site_pos(self.left_ee);
        [
            0.5 * (r[0] + l[0]),
            0.5 * (r[1] + l[1]),
            0.5 * (r[2] + l[2]),
        ]
    }

    /// The object's position as the observation reports it (m).
    pub fn obj_pos(&self, sim: &Sim) -> [f64; 3] {
        self.resolved_pos(sim, self.obj_pos)
    }

    pub(super) fn resolved_pos(&self, sim: &Sim, source: Resolved) -> [f64; 3] {
        match source {
            Resolved::Body(b, off) => add3(sim.body_pos(b), off),
            Resolved::Geom(g) => sim.geom_pos(g),
            Resolved::Site(s) => sim.site_pos(s),
            Resolved::SiteOffset(s, off) => add3(sim.site_pos(s), off),
            Resolved::BodyRim(b, r) => {
                let theta = self.object_joint(sim);
                add3(sim.body_pos(b), [r * theta.sin(), -r * theta.cos(), 0.0])
            }
        }
    }

    /// The value of the object's joint now (its first qpos entry).
    pub fn object_joint(&self, sim: &Sim) -> f64 {
        sim.data().qpos()[self.obj_qpos]
    }

    /// The qpos and qvel addresses of the object's joint.
    pub fn object_joint_adr(&self) -> (usize, usize) {
        (self.obj_qpos, self.obj_qvel)
    }

    /// Places a free object at `pos` (its orientation kept as it is) and stops it.
    pub fn place_free_object(&self, sim: &mut Sim, pos: [f64; 3]) {
        let (qa, va) = (self.obj_qpos, self.obj_qvel);
        let d = sim.data_mut();
        d.qpos_mut()[qa..qa + 3].copy_from_slice(&pos);
        d.qvel_mut()[va..va + 6].fill(0.0);
    }

    /// Sets the object's single joint (hinge / slide) and zeroes its velocity if asked.
    pub fn set_object_joint(&self, sim: &mut Sim, value: f64, zero_vel: bool) {
        let (qa, va) = (self.obj_qpos, self.obj_qvel);
        let d = sim.data_mut();
        d.qpos_mut()[qa] = value;
        if zero_vel {
            d.qvel_mut()[va] = 0.0;
        }
    }

    /// Left and right pad positions now.
    pub fn pads(&self, sim: &Sim) -> ([f64; 3], [f64; 3]) {
        (sim.body_pos(self.left_pad), sim.body_pos(self.right_pad))
    }
}

/// The 3-vector at `i..i + 3` of a context (the random vector).
pub fn c3(context: &[f64], i: usize) -> [f64; 3] {
    [context[i], context[i + 1], context[i + 2]]
}

/// The quaternion (x y z w) of a row-major rotation matrix, by the largest of the
/// diagonal and the trace (the component chosen by that maximum comes out positive).
pub fn mat_to_quat_xyzw(m: &[f64; 9]) -> [f64; 4] {
    let at = |i: usize, j: usize| m[3 * i + j];
    let trace = at(0, 0) + at(1, 1) + at(2, 2);
    let decision = [at(0, 0), at(1, 1), at(2, 2), trace];
    let mut choice = 0;
    for k in 1..4 {
        if decision[k] > decision[choice] {
            choice = k;
        }
    }
    let mut q = [0.0; 4];
    if choice == 3 {
        q[0] = at(2, 1) - at(1, 2);
        q[1] = at(0, 2) - at(2, 0);
        q[2] = at(1, 0) - at(0, 1);
        q[3] = 1.0 + trace;
    } else {
        let i = choice;
        let j = (i + 1) % 3;
        let k = (j + 1) % 3;
        q[i] = 1.0 - trace + 2.0 * at(i, i);
        q[j] = at(j, i) + at(i, j);
        q[k] = at(k, i) + at(i, k);
        q[3] = at(k, j) - at(j, k);
    }
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    q.map(|x| x / n)
}

/// The quaternion a resolved orientation source gives now.
pub(super) fn quat_of(sim: &Sim, source: ResolvedQuat) -> [f64; 4] {
    let d = sim.data();
    match source {
        ResolvedQuat::GeomMat(g) => mat_to_quat_xyzw(&d.geom_xmat()[g]),
        ResolvedQuat::SiteMat(s) => mat_to_quat_xyzw(&d.site_xmat()[s]),
        ResolvedQuat::BodyQuat(b) => d.xquat()[b],
        ResolvedQuat::Zero => [0.0; 4],
        ResolvedQuat::Fixed(q) => q,
        ResolvedQuat::BodyMat(b) => mat_to_quat_xyzw(&d.xmat()[b]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-12;

    #[test]
    fn identity_and_axis_rotations_give_their_quaternions() {
        let id = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        assert_eq!(mat_to_quat_xyzw(&id), [0.0, 0.0, 0.0, 1.0]);
        // 90° about z: R = [[0, −1, 0], [1, 0, 0], [0, 0, 1]] → (0, 0, sin 45°, cos 45°).
        let rz = [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        let q = mat_to_quat_xyzw(&rz);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        for (a, b) in q.iter().zip([0.0, 0.0, h, h]) {
            assert!((a - b).abs() < TOL, "{q:?}");
        }
        // 180° about x: diag(1, −1, −1) → (1, 0, 0, 0) (the x branch).
        let rx = [1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0];
        let q = mat_to_quat_xyzw(&rx);
        for (a, b) in q.iter().zip([1.0, 0.0, 0.0, 0.0]) {
            assert!((a - b).abs() < TOL, "{q:?}");
        }
    }
}
