//! The element ids a Meta-World task's model is resolved to once, at construction: the
//! Sawyer base's bodies, sites and joints, and the task's object, fixture and extras.

use super::types::{MetaWorldTask, PosSource, QuatSource, TaskSpec};
use crate::EnvError;
use crate::sim::Sim;

/// Resolved element ids of one task's model.
#[derive(Clone, Copy, Debug)]
pub(super) struct Ids {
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
    /// qpos / qvel address of the task's object joint (free joint or hinge / slide).
    pub(super) obj_qpos: usize,
    pub(super) obj_qvel: usize,
    /// A body the reset moves (door, drawer, button box, window, hole box).
    pub(super) fixture: Option<usize>,
    /// Extra sites: peg head and the hole box corners ×4 (peg-insert-side); hole and
    /// button start (buttons); the goal (handle-press).
    pub(super) sites: [usize; 5],
    /// A second object's position (observation 11..14): the stick tasks' thermos point,
    /// hammer's nail.
    pub(super) obj2: Option<Resolved>,
    /// qpos / qvel address of a second object's joints (the thermos' two slides).
    pub(super) obj2_qpos: usize,
    pub(super) obj2_qvel: usize,
    /// Geoms whose contacts a task reads: main object, left pad, right pad (stick-push).
    pub(super) geoms: [usize; 3],
    /// A body whose orientation the observation reports for the second object
    /// (observation 14..18; hammer: the nail), else zeros there.
    pub(super) obj2_quat: Option<usize>,
    /// qpos address of a second joint the reward reads (hammer: the nail's slide).
    pub(super) aux_qpos: Option<usize>,
}

#[derive(Clone, Copy, Debug)]
pub(super) enum Resolved {
    Body(usize, [f64; 3]),
    Geom(usize),
    Site(usize),
    SiteOffset(usize, [f64; 3]),
    BodyRim(usize, f64),
}

#[derive(Clone, Copy, Debug)]
pub(super) enum ResolvedQuat {
    GeomMat(usize),
    SiteMat(usize),
    BodyQuat(usize),
    Zero,
    Fixed([f64; 4]),
    BodyMat(usize),
}

pub(super) fn resolve(sim: &Sim, task: MetaWorldTask, tspec: &TaskSpec) -> Result<Ids, EnvError> {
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
    let obj_pos = match tspec.obj_pos {
        PosSource::Body(b, off) => Resolved::Body(sim.body_id(b)?, off),
        PosSource::Geom(g) => Resolved::Geom(sim.geom_id(g)?),
        PosSource::Site(s) => Resolved::Site(sim.site_id(s)?),
        PosSource::SiteOffset(s, off) => Resolved::SiteOffset(sim.site_id(s)?, off),
        PosSource::BodyRim(b, r) => Resolved::BodyRim(sim.body_id(b)?, r),
    };
    let obj_quat = match tspec.obj_quat {
        QuatSource::GeomMat(g) => ResolvedQuat::GeomMat(sim.geom_id(g)?),
        QuatSource::SiteMat(s) => ResolvedQuat::SiteMat(sim.site_id(s)?),
        QuatSource::BodyQuat(b) => ResolvedQuat::BodyQuat(sim.body_id(b)?),
        QuatSource::Zero => ResolvedQuat::Zero,
        QuatSource::Fixed(q) => ResolvedQuat::Fixed(q),
        QuatSource::BodyMat(b) => ResolvedQuat::BodyMat(sim.body_id(b)?),
    };
    let joint_of_body = |body: &str| -> Result<(usize, usize), EnvError> {
        let b = sim.body_id(body)?;
        let j = model.body_jntadr()[b];
        if j < 0 {
            return Err(EnvError::MissingElement {
                model: tspec.model_file.to_string(),
                kind: "joint of body",
                name: body.to_string(),
            });
        }
        let j = j as usize;
        Ok((
            model.jnt_qposadr()[j] as usize,
            model.jnt_dofadr()[j] as usize,
        ))
    };
    let joint = |name: &str| -> Result<(usize, usize), EnvError> {
        let q = sim.joint_qpos_adr(name)?;
        let id = model
            .name_to_id(mujoco_rs::prelude::MjtObjBase::mjOBJ_JOINT, name)
            .unwrap_or(0);
        Ok((q, model.jnt_dofadr()[id] as usize))
    };
    use MetaWorldTask::*;
    let mut obj2 = None;
    let (mut obj2_qpos, mut obj2_qvel, mut geoms) = (0, 0, [0; 3]);
    let ((obj_qpos, obj_qvel), fixture, sites) = match task {
        Reach | Push | PickPlace | ReachWall | PushWall | PickPlaceWall | HandInsert
        | PickOutOfHole => (joint("objjoint")?, None, [0; 5]),
        DrawerOpen => (joint("goal_slidey")?, Some(sim.body_id("drawer")?), [0; 5]),
        WindowClose => (joint("window_slide")?, Some(sim.body_id("window")?), [0; 5]),
        PlateSlide | PlateSlideSide | PlateSlideBack | PlateSlideBackSide => {
            let (x, vx) = joint("goal_slidex")?;
            let (y, vy) = joint("goal_slidey")?;
            if (y, vy) != (x + 1, vx + 1) {
                return Err(EnvError::ModelMismatch {
                    model: tspec.model_file.to_string(),
                    what: "qpos address of goal_slidey",
                    expected: x + 1,
                    got: y,
                });
            }
            // The goal slot moves with the goal (plate-slide) or the plate's start
            // (back-side); the other two leave it where the model has it (the reference
            // writes its computed position only, which the next kinematics overwrite).
            let fixture = match task {
                PlateSlide | PlateSlideBackSide => Some(sim.body_id("puck_goal")?),
                _ => None,
            };
            ((x, vx), fixture, [0; 5])
        }
        HandlePress | HandlePressSide => (
            joint_of_body("handle_link")?,
            Some(sim.body_id("box")?),
            [sim.site_id("goalPress")?, 0, 0, 0, 0],
        ),
        FaucetOpen | FaucetClose => (
            joint("knob_Joint_1")?,
            Some(sim.body_id("faucetBase")?),
            [0; 5],
        ),
        DialTurn => (joint("knob_Joint_1")?, Some(sim.body_id("dial")?), [0; 5]),
        // The mug's free joint (the button's slide stays at its reset value 0).
        CoffeeButton => (
            joint_of_body("obj")?,
            Some(sim.body_id("coffee_machine")?),
            [0; 5],
        ),
        HandlePull | HandlePullSide => (
            joint_of_body("handle_link")?,
            Some(sim.body_id("box")?),
            [sim.site_id("goalPull")?, 0, 0, 0, 0],
        ),
        DoorOpen | DoorClose => (joint("doorjoint")?, Some(sim.body_id("door")?), [0; 5]),
        DoorLock | DoorUnlock => (
            joint_of_body("lock_link")?,
            Some(sim.body_id("door")?),
            [0; 5],
        ),
        BoxClose => (
            joint_of_body("boxbodytop")?,
            Some(sim.body_id("boxbody")?),
            [0; 5],
        ),
        PegUnplugSide => (joint_of_body("plug1")?, Some(sim.body_id("box")?), [0; 5]),
        ShelfPlace => (joint("objjoint")?, Some(sim.body_id("shelf")?), [0; 5]),
        Hammer => {
            // The nail is the observation's second object (position and orientation).
            obj2 = Some(Resolved::Body(sim.body_id("nail_link")?, [0.0; 3]));
            (joint_of_body("hammerbody")?, None, [0; 5])
        }
        LeverPull => (joint("LeverAxis")?, Some(sim.body_id("lever")?), [0; 5]),
        Disassemble | Assembly => (
            joint_of_body("RoundNut")?,
            Some(sim.body_id("peg")?),
            [sim.site_id("RoundNut")?, 0, 0, 0, 0],
        ),
        DrawerClose => (joint("goal_slidey")?, Some(sim.body_id("drawer")?), [0; 5]),
        ButtonPress | ButtonPressWall | ButtonPressTopdown | ButtonPressTopdownWall => (
            joint("btnbox_joint")?,
            Some(sim.body_id("box")?),
            [sim.site_id("hole")?, sim.site_id("buttonStart")?, 0, 0, 0],
        ),
        WindowOpen => (joint("window_slide")?, Some(sim.body_id("window")?), [0; 5]),
        PegInsertSide => (
            joint_of_body("peg")?,
            Some(sim.body_id("box")?),
            [
                sim.site_id("pegHead")?,
                sim.site_id("bottom_right_corner_collision_box_1")?,
                sim.site_id("top_left_corner_collision_box_1")?,
                sim.site_id("bottom_right_corner_collision_box_2")?,
                sim.site_id("top_left_corner_collision_box_2")?,
            ],
        ),
        PushBack | Sweep | SweepInto | BinPicking => (joint_of_body("obj")?, None, [0; 5]),
        Soccer => (
            joint_of_body("soccer_ball")?,
            Some(sim.body_id("goal_whole")?),
            [0; 5],
        ),
        CoffeePush | CoffeePull => (
            joint_of_body("obj")?,
            Some(sim.body_id("coffee_machine")?),
            [0; 5],
        ),
        Basketball => (
            joint_of_body("bsktball")?,
            Some(sim.body_id("basket_goal")?),
            [sim.site_id("goal")?, 0, 0, 0, 0],
        ),
        StickPush | StickPull => {
            let insertion = sim.site_id("insertion")?;
            // Stick-push observes the thermos 0.09 m behind its insertion point.
            obj2 = Some(if task == StickPush {
                Resolved::SiteOffset(insertion, [0.0, 0.09, 0.0])
            } else {
                Resolved::Site(insertion)
            });
            (obj2_qpos, obj2_qvel) = joint("obj_slidex")?;
            let (y, vy) = joint("obj_slidey")?;
            if (y, vy) != (obj2_qpos + 1, obj2_qvel + 1) {
                return Err(EnvError::ModelMismatch {
                    model: tspec.model_file.to_string(),
                    what: "qpos address of obj_slidey",
                    expected: obj2_qpos + 1,
                    got: y,
                });
            }
            geoms = [
                sim.geom_id("objGeom")?,
                sim.geom_id("leftpad_geom")?,
                sim.geom_id("rightpad_geom")?,
            ];
            (
                joint_of_body("stick")?,
                None,
                [insertion, sim.site_id("stick_end")?, 0, 0, 0],
            )
        }
    };
    Ok(Ids {
        mocap: mocap as usize,
        hand: sim.body_id("hand")?,
        right_claw: sim.body_id("rightclaw")?,
        left_claw: sim.body_id("leftclaw")?,
        left_pad: sim.body_id("leftpad")?,
        right_pad: sim.body_id("rightpad")?,
        right_ee: sim.site_id("rightEndEffector")?,
        left_ee: sim.site_id("leftEndEffector")?,
        r_close_qpos: sim.joint_qpos_adr("r_close")?,
        obj_pos,
        obj_quat,
        obj_qpos,
        obj_qvel,
        fixture,
        sites,
        obj2,
        obj2_qpos,
        obj2_qvel,
        geoms,
        obj2_quat: match task {
            Hammer => Some(sim.body_id("nail_link")?),
            _ => None,
        },
        aux_qpos: match task {
            Hammer => Some(sim.joint_qpos_adr("NailSlideJoint")?),
            _ => None,
        },
    })
}
