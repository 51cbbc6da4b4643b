//! Scripted controllers, one per Meta-World task, written from each task's geometry:
//! each must reach the task's success in at least 8 of 10 seeded episodes. An episode
//! stops at its first success (the horizon otherwise).
//!
//! The controllers steer the TCP (the fingertips' midpoint) towards waypoints with a
//! saturated proportional law; the waypoints come from the object (observation 4..7) and
//! the goal (observation 36..39) and the task's known layout.

mod oracle_support;

use envs::Env;
use envs::tasks::metaworld::{MetaWorld, MetaWorldConfig, MetaWorldTask};
use oracle_support::*;
#[test]
fn reach_oracle() {
    check(MetaWorldTask::Reach, |env, obs, _| {
        toward(env.tcp(), View(obs).goal(), -1.0)
    });
}

/// Above the puck, down around it, close, then (push) slide it or (pick-place) lift and
/// carry it; the TCP is steered, so the puck sits between the fingers.
fn puck(env: &MetaWorld, obs: &[f64], m: &mut Memory, lift: bool) -> [f64; 4] {
    let v = View(obs);
    let tcp = env.tcp();
    let obj = v.obj();
    if let Some(a) = Grasp::over(obj, 0.1, 12).step(tcp, m) {
        return a;
    }
    match m.phase {
        _ if !lift => toward(tcp, v.goal(), 1.0),
        3 => {
            if obj[2] > 0.08 {
                m.phase = 4;
            }
            toward(tcp, add(obj, [0.0, 0.0, 0.1]), 1.0)
        }
        _ => toward(tcp, v.goal(), 1.0),
    }
}

#[test]
fn push_oracle() {
    check(MetaWorldTask::Push, |env, obs, m| puck(env, obs, m, false));
}

#[test]
fn pick_place_oracle() {
    check(MetaWorldTask::PickPlace, |env, obs, m| {
        puck(env, obs, m, true)
    });
}

/// The door turns about a vertical hinge 0.185 m in −x and 0.1 m in −y of the door
/// body (the context); its handle sits 0.325 m out along the door. Put the fingers on the
/// handle's trailing side and push it along its arc (clockwise seen from above) until it
/// has swung round.
#[test]
fn door_open_oracle() {
    check(MetaWorldTask::DoorOpen, |env, obs, m| {
        let tcp = env.tcp();
        let handle = View(obs).obj();
        let door = env.context();
        let hinge = [door[0] - 0.185, door[1] - 0.1, handle[2]];
        // Direction of the handle's motion as the door opens.
        let t = tangent(handle, &hinge, false);
        let scaled = |k: f64| [t[0] * k, t[1] * k, 0.0];
        let behind = add(handle, scaled(-0.04));
        let above = add(behind, [0.0, 0.0, 0.12]);
        from_above(tcp, above, behind, 0.015, -1.0, m)
            .unwrap_or_else(|| toward(tcp, add(handle, scaled(0.06)), 1.0))
    });
}

/// The drawer starts open towards the robot; the hand starts behind its handle. Rise,
/// come round in front of the handle, go down to it and push towards +y.
#[test]
fn drawer_close_oracle() {
    check(MetaWorldTask::DrawerClose, |env, obs, m| {
        let tcp = env.tcp();
        let v = View(obs);
        let handle = v.obj();
        let front = add(handle, [0.0, -0.06, 0.0]);
        match m.phase {
            0 => {
                if tcp[2] > handle[2] + 0.15 {
                    m.phase = 1;
                }
                toward(tcp, [tcp[0], tcp[1], handle[2] + 0.2], -1.0)
            }
            1 => {
                let above = add(front, [0.0, 0.0, 0.2]);
                if norm(sub(tcp, above)) < 0.02 {
                    m.phase = 2;
                }
                toward(tcp, above, -1.0)
            }
            2 => {
                if (tcp[2] - front[2]).abs() < 0.015 {
                    m.phase = 3;
                }
                toward(tcp, front, -1.0)
            }
            _ => toward(tcp, [handle[0], v.goal()[1] + 0.05, handle[2]], -1.0),
        }
    });
}

/// The button faces the robot: line the closed fingers up with it in x and z, then push
/// along +y past the goal.
fn press_forward(env: &MetaWorld, obs: &[f64], m: &mut Memory) -> [f64; 4] {
    let tcp = env.tcp();
    let v = View(obs);
    let button = v.obj();
    match m.phase {
        0 => {
            let front = [button[0], tcp[1].min(button[1] - 0.08), button[2]];
            if (tcp[0] - button[0]).abs() < 0.01 && (tcp[2] - button[2]).abs() < 0.01 {
                m.phase = 1;
            }
            toward(tcp, front, 1.0)
        }
        _ => toward(tcp, [button[0], v.goal()[1] + 0.05, button[2]], 1.0),
    }
}

#[test]
fn button_press_oracle() {
    check(MetaWorldTask::ButtonPress, press_forward);
}

/// The window slides towards +x: put the fingers against the handle's −x side and push
/// towards +x past the goal.
#[test]
fn window_open_oracle() {
    check(MetaWorldTask::WindowOpen, |env, obs, m| {
        let tcp = env.tcp();
        let v = View(obs);
        let handle = v.obj();
        let behind = add(handle, [-0.04, 0.0, -0.03]);
        let above = add(behind, [0.0, 0.0, 0.15]);
        from_above(tcp, above, behind, 0.015, -1.0, m)
            .unwrap_or_else(|| toward(tcp, [v.goal()[0] + 0.1, behind[1], behind[2]], -1.0))
    });
}

/// Grasp the peg at its grasp site, lift it, line its head up with the hole in front of
/// the box (the goal), then push it in towards −x.
#[test]
fn peg_insert_side_oracle() {
    check(MetaWorldTask::PegInsertSide, |env, obs, m| {
        let tcp = env.tcp();
        let v = View(obs);
        let peg = v.obj();
        let goal = v.goal();
        let head = env
            .sim()
            .site_pos(env.sim().site_id("pegHead").expect("peg head site"));
        // Below the grasp site; the approach starts 0.12 m above the site itself.
        let grasp = Grasp {
            above: add(peg, [0.0, 0.0, 0.12]),
            ..Grasp::over(add(peg, [0.0, 0.0, -0.015]), 0.0, 20)
        };
        if let Some(a) = grasp.step(tcp, m) {
            return a;
        }
        match m.phase {
            3 => {
                if peg[2] > goal[2] {
                    m.phase = 4;
                    m.offset = sub(tcp, head);
                }
                toward(tcp, add(peg, [0.0, 0.0, 0.15]), 1.0)
            }
            4 => {
                let start = add(add(goal, m.offset), [0.12, 0.0, 0.0]);
                if norm(sub(tcp, start)) < 0.01 {
                    m.phase = 5;
                }
                toward(tcp, start, 1.0)
            }
            _ => toward(tcp, add(add(goal, m.offset), [-0.03, 0.0, 0.0]), 1.0),
        }
    });
}

/// Over the wall: rise first, then straight to the goal.
#[test]
fn reach_wall_oracle() {
    check(MetaWorldTask::ReachWall, |env, obs, m| {
        let tcp = env.tcp();
        let goal = View(obs).goal();
        if m.phase == 0 {
            if tcp[2] > 0.28 {
                m.phase = 1;
            }
            return toward(tcp, [tcp[0], tcp[1], 0.3], -1.0);
        }
        toward(tcp, goal, -1.0)
    });
}

/// The drawer opens towards the robot (−y): grasp its handle bar from above (the fingers
/// close along y, across the bar), then pull towards −y past the goal.
#[test]
fn drawer_open_oracle() {
    check(MetaWorldTask::DrawerOpen, |env, obs, m| {
        let tcp = env.tcp();
        let v = View(obs);
        let handle = v.obj();
        Grasp::over(handle, 0.12, 12)
            .step(tcp, m)
            .unwrap_or_else(|| toward(tcp, [handle[0], v.goal()[1] - 0.05, handle[2]], 1.0))
    });
}

/// The window starts open (+x): fingers against the handle's +x side, push towards −x.
#[test]
fn window_close_oracle() {
    check(MetaWorldTask::WindowClose, |env, obs, m| {
        let tcp = env.tcp();
        let v = View(obs);
        let handle = v.obj();
        let behind = add(handle, [0.04, 0.0, -0.03]);
        let above = add(behind, [0.0, 0.0, 0.15]);
        from_above(tcp, above, behind, 0.015, -1.0, m)
            .unwrap_or_else(|| toward(tcp, [v.goal()[0] - 0.1, behind[1], behind[2]], -1.0))
    });
}

/// Grasp the puck as in pick-place, lift it above the wall, carry it over, set it down at
/// the goal (push-wall's success only asks for the puck at the goal).
fn over_the_wall(env: &MetaWorld, obs: &[f64], m: &mut Memory) -> [f64; 4] {
    let v = View(obs);
    let tcp = env.tcp();
    let goal = v.goal();
    if m.phase < 3 {
        return puck(env, obs, m, true);
    }
    Carry {
        height: 0.3,
        risen: tcp[2] > 0.28,
        via: [goal[0], goal[1], 0.3],
        via_tol: 0.02,
        via_xy: false,
        dest: goal,
    }
    .step(tcp, m)
}

#[test]
fn push_wall_oracle() {
    check(MetaWorldTask::PushWall, over_the_wall);
}

#[test]
fn pick_place_wall_oracle() {
    check(MetaWorldTask::PickPlaceWall, over_the_wall);
}

/// As button-press: line up in x and z in front of the button, then push along +y.
#[test]
fn button_press_wall_oracle() {
    check(MetaWorldTask::ButtonPressWall, |env, obs, m| {
        let tcp = env.tcp();
        let v = View(obs);
        let button = v.obj();
        match m.phase {
            0 => {
                // Over the wall first.
                if tcp[2] > 0.25 {
                    m.phase = 1;
                }
                toward(tcp, [tcp[0], tcp[1], 0.3], 1.0)
            }
            1 => {
                let front = [button[0], button[1] - 0.06, button[2]];
                if norm(sub(tcp, front)) < 0.01 {
                    m.phase = 2;
                }
                let via = if tcp[1] < button[1] - 0.15 {
                    [button[0], tcp[1] + 0.05, 0.3]
                } else {
                    front
                };
                toward(tcp, via, 1.0)
            }
            _ => toward(tcp, [button[0], v.goal()[1] + 0.05, button[2]], 1.0),
        }
    });
}

/// The button faces up: above it, then press down past the goal.
fn topdown(env: &MetaWorld, obs: &[f64], m: &mut Memory) -> [f64; 4] {
    let tcp = env.tcp();
    let v = View(obs);
    let button = v.obj();
    match m.phase {
        0 => {
            let above = add(button, [0.0, 0.0, 0.08]);
            if norm(sub(tcp, above)) < 0.01 {
                m.phase = 1;
            }
            let via = if tcp[2] < 0.25 && xy_dist(tcp, button) > 0.05 {
                [tcp[0], tcp[1], 0.3]
            } else {
                above
            };
            toward(tcp, via, 1.0)
        }
        _ => toward(tcp, [button[0], button[1], v.goal()[2] - 0.05], 1.0),
    }
}

#[test]
fn button_press_topdown_oracle() {
    check(MetaWorldTask::ButtonPressTopdown, topdown);
}

#[test]
fn button_press_topdown_wall_oracle() {
    check(MetaWorldTask::ButtonPressTopdownWall, topdown);
}

/// The door starts open by 90° (its handle towards the robot, in −y of the hinge): push
/// the handle along its arc back towards the frame (+x, +y).
#[test]
fn door_close_oracle() {
    check(MetaWorldTask::DoorClose, |env, obs, m| {
        let tcp = env.tcp();
        let handle = View(obs).obj();
        let door = env.context();
        let hinge = [door[0] - 0.185, door[1] - 0.1, handle[2]];
        // Direction of the handle's motion as the door closes (counter-clockwise).
        let t = tangent(handle, &hinge, true);
        let scaled = |k: f64| [t[0] * k, t[1] * k, 0.0];
        let behind = add(handle, scaled(-0.05));
        let above = add(behind, [0.0, 0.0, 0.12]);
        from_above(tcp, above, behind, 0.015, -1.0, m)
            .unwrap_or_else(|| toward(tcp, add(handle, scaled(0.06)), -1.0))
    });
}

/// Phases 0 and 1 of a plate push with closed fingers: to 0.1 m above `behind` (within
/// 15 mm), then down to it (within 1 cm in z); `None` from phase 2 on.
fn down_behind(tcp: [f64; 3], behind: [f64; 3], m: &mut Memory) -> Option<[f64; 4]> {
    match m.phase {
        0 => {
            let above = add(behind, [0.0, 0.0, 0.1]);
            if norm(sub(tcp, above)) < 0.015 {
                m.phase = 1;
            }
            Some(toward(tcp, above, 1.0))
        }
        1 => {
            if (tcp[2] - behind[2]).abs() < 0.01 {
                m.phase = 2;
            }
            Some(toward(tcp, behind, 1.0))
        }
        _ => None,
    }
}

/// The plate starts under the hand: go round to its −y side, down to the table, push it
/// along +y (its x following the goal's) until its centre sits on the goal.
#[test]
fn plate_slide_oracle() {
    check(MetaWorldTask::PlateSlide, |env, obs, m| {
        let tcp = env.tcp();
        let v = View(obs);
        let plate = v.obj();
        let goal = v.goal();
        let behind = [plate[0], plate[1] - 0.08, plate[2]];
        down_behind(tcp, behind, m).unwrap_or_else(|| {
            let push = [goal[0] + (goal[0] - plate[0]), goal[1] - 0.06, plate[2]];
            toward(tcp, push, 1.0)
        })
    });
}

/// Above the handle's grip, then press it down past the goal.
fn handle_down(env: &MetaWorld, obs: &[f64], m: &mut Memory) -> [f64; 4] {
    let tcp = env.tcp();
    let v = View(obs);
    let handle = v.obj();
    match m.phase {
        0 => {
            let above = add(handle, [0.0, 0.0, 0.04]);
            if norm(sub(tcp, above)) < 0.01 {
                m.phase = 1;
            }
            toward(tcp, above, 1.0)
        }
        _ => toward(tcp, [handle[0], handle[1], v.goal()[2] - 0.05], 1.0),
    }
}

#[test]
fn handle_press_oracle() {
    check(MetaWorldTask::HandlePress, handle_down);
}

/// The side handle points along +x; its grip end is pressed the same way.
#[test]
fn handle_press_side_oracle() {
    check(MetaWorldTask::HandlePressSide, handle_down);
}

/// Push a plate along −x from behind (plate-slide-side): above the point 0.08 m behind
/// it, down to the table, then towards 0.03 m short of the goal. The plate's y slide
/// starts at y = 0.6, so the goal's y is clamped to that before the sideways error (doubled
/// to steer the plate onto the goal's line) is added.
fn push_plate_side(env: &MetaWorld, obs: &[f64], m: &mut Memory) -> [f64; 4] {
    let tcp = env.tcp();
    let v = View(obs);
    let plate = v.obj();
    let goal = v.goal();
    let behind = [plate[0] + 0.08, plate[1], plate[2]];
    down_behind(tcp, behind, m).unwrap_or_else(|| {
        let gy = goal[1].max(PLATE_Y_MIN);
        toward(tcp, [goal[0] + 0.03, gy + (gy - plate[1]), plate[2]], 1.0)
    })
}

/// The lowest y the plate's slide allows (m): the slide's lower limit 0 at the channel's
/// y of 0.6.
const PLATE_Y_MIN: f64 = 0.6;

#[test]
fn plate_slide_side_oracle() {
    check(MetaWorldTask::PlateSlideSide, push_plate_side);
}

/// Drag a plate that sits inside its goal slot out along the horizontal unit direction
/// `dir` (the slot blocks the side behind it): the closed fingers are pressed onto the
/// plate's leading half and moved to the goal; friction carries the plate.
fn drag_plate(env: &MetaWorld, obs: &[f64], m: &mut Memory, dir: [f64; 2]) -> [f64; 4] {
    let tcp = env.tcp();
    let v = View(obs);
    let plate = v.obj();
    let goal = v.goal();
    let on = [
        plate[0] + 0.03 * dir[0],
        plate[1] + 0.03 * dir[1],
        plate[2] - 0.03,
    ];
    match m.phase {
        0 => {
            let above = [on[0], on[1], plate[2] + 0.1];
            if xy_dist(tcp, above) < 0.01 {
                m.phase = 1;
            }
            toward(tcp, above, 1.0)
        }
        1 => {
            m.count += 1;
            if m.count > 40 {
                m.phase = 2;
            }
            toward(tcp, on, 1.0)
        }
        _ => {
            let to = [
                goal[0] + 0.03 * dir[0] + (goal[0] - plate[0]) * dir[1].abs(),
                goal[1] + 0.03 * dir[1] + (goal[1] - plate[1]) * dir[0].abs(),
                on[2],
            ];
            toward(tcp, to, 1.0)
        }
    }
}

#[test]
fn plate_slide_back_oracle() {
    check(MetaWorldTask::PlateSlideBack, |env, obs, m| {
        drag_plate(env, obs, m, [0.0, -1.0])
    });
}

#[test]
fn plate_slide_back_side_oracle() {
    check(MetaWorldTask::PlateSlideBackSide, |env, obs, m| {
        drag_plate(env, obs, m, [1.0, 0.0])
    });
}

/// Lift a pressed-down handle from below: the closed fingers come in low from the robot's
/// side (0.07 m in −y, 0.05 m below the handle's reference site), move under the site and
/// rise slowly (at most 3 mm per step: the handle's slide is strongly damped, and a fast
/// rise pushes the fingers aside) to the goal's height; the handle rides on them.
fn lift_from_below(env: &MetaWorld, obs: &[f64], m: &mut Memory) -> [f64; 4] {
    let tcp = env.tcp();
    let v = View(obs);
    let handle = v.obj();
    let under = add(handle, [0.0, 0.0, -0.05]);
    let front = add(under, [0.0, -0.07, 0.0]);
    match m.phase {
        0 => {
            if xy_dist(tcp, front) < 0.01 && tcp[2] < front[2] + 0.015 {
                m.phase = 1;
            }
            toward(tcp, front, 1.0)
        }
        1 => {
            if xy_dist(tcp, under) < 0.01 {
                m.phase = 2;
            }
            toward(tcp, under, 1.0)
        }
        _ => {
            let mut a = toward(tcp, [handle[0], handle[1], v.goal()[2] - 0.02], 1.0);
            a[2] = a[2].min(0.3);
            a
        }
    }
}

#[test]
fn handle_pull_oracle() {
    check(MetaWorldTask::HandlePull, lift_from_below);
}

#[test]
fn handle_pull_side_oracle() {
    check(MetaWorldTask::HandlePullSide, lift_from_below);
}

/// The coffee button faces the robot at 0.3 m: line the TCP up in front of it, then push
/// along +y past the goal.
#[test]
fn coffee_button_oracle() {
    check(MetaWorldTask::CoffeeButton, press_forward);
}

/// The faucet's handle (0.175 m long, 0.125 m up) turns about a vertical axis through the
/// faucet's base (the context): put the fingers 0.04 m behind the handle's tip along the
/// turning direction (`ccw`: counter-clockwise seen from above, which opens), `lift`
/// above the observed tip, then keep pushing the tip along its arc.
fn turn_about_base(env: &MetaWorld, obs: &[f64], m: &mut Memory, ccw: bool, lift: f64) -> [f64; 4] {
    let tcp = env.tcp();
    let tip = add(View(obs).obj(), [0.0, 0.0, lift]);
    let t = tangent(tip, env.context(), ccw);
    let at = |k: f64| [tip[0] + k * t[0], tip[1] + k * t[1], tip[2]];
    let behind = at(-0.04);
    from_above(tcp, add(behind, [0.0, 0.0, 0.1]), behind, 0.01, 1.0, m)
        .unwrap_or_else(|| toward(tcp, at(0.05), 1.0))
}

#[test]
fn faucet_open_oracle() {
    check(MetaWorldTask::FaucetOpen, |env, obs, m| {
        turn_about_base(env, obs, m, true, 0.0)
    });
}

#[test]
fn faucet_close_oracle() {
    check(MetaWorldTask::FaucetClose, |env, obs, m| {
        turn_about_base(env, obs, m, false, 0.0)
    });
}

/// The dial's knob is a bar along its rim point's radius, 0.036–0.066 m up: push the bar's
/// end round (counter-clockwise) as the faucet's handle, at the bar's height.
#[test]
fn dial_turn_oracle() {
    check(MetaWorldTask::DialTurn, |env, obs, m| {
        turn_about_base(env, obs, m, true, 0.05)
    });
}

/// As pick-place: grasp the block, lift it, carry it to the goal inside the hole.
#[test]
fn hand_insert_oracle() {
    check(MetaWorldTask::HandInsert, |env, obs, m| {
        puck(env, obs, m, true)
    });
}

/// As pick-place: the block sits in a hole, so the grasp goes down into it.
#[test]
fn pick_out_of_hole_oracle() {
    check(MetaWorldTask::PickOutOfHole, |env, obs, m| {
        puck(env, obs, m, true)
    });
}

/// Grasp an object at `grip_z` above its observed position (from above, fingers open),
/// close, then drag it along the table so that the grasp point goes to `dest(goal)`.
fn grasp_and_drag(
    env: &MetaWorld,
    obs: &[f64],
    m: &mut Memory,
    grip_z: f64,
    dest: fn([f64; 3]) -> [f64; 3],
) -> [f64; 4] {
    let v = View(obs);
    let tcp = env.tcp();
    let grasp = add(v.obj(), [0.0, 0.0, grip_z]);
    let keep = Grasp {
        keep: Some(grasp),
        ..Grasp::over(grasp, 0.1, 15)
    };
    keep.step(tcp, m).unwrap_or_else(|| {
        // At the grasp's height, fixed when the fingers closed.
        let goal = dest(v.goal());
        toward(tcp, [goal[0], goal[1], m.offset[2]], 1.0)
    })
}

/// The block is grasped and dragged back (−y) onto the goal.
#[test]
fn push_back_oracle() {
    check(MetaWorldTask::PushBack, |env, obs, m| {
        grasp_and_drag(env, obs, m, 0.0, |g| g)
    });
}

/// The block is grasped and dragged along +x to the goal at the table's edge.
#[test]
fn sweep_oracle() {
    check(MetaWorldTask::Sweep, |env, obs, m| {
        grasp_and_drag(env, obs, m, 0.02, |g| g)
    });
}

/// The block (its centre 0.07 m up on this table) is grasped and dragged over the hole
/// (only its xy distance counts).
#[test]
fn sweep_into_oracle() {
    check(MetaWorldTask::SweepInto, |env, obs, m| {
        grasp_and_drag(env, obs, m, 0.0, |g| g)
    });
}

/// The ball rolls almost without resistance, and a diagonal push sends it onto a post of
/// the goal: grasp it, carry it to 0.12 m in front of the goal's mouth (which faces −y),
/// let go, come down 0.06 m behind it and push it slowly (at most 2 mm per step) along +y
/// with the closed fingers' flat side, so it rolls in.
#[test]
fn soccer_oracle() {
    check(MetaWorldTask::Soccer, |env, obs, m| {
        let tcp = env.tcp();
        let v = View(obs);
        let ball = v.obj();
        let goal = v.goal();
        let front = [goal[0], goal[1] - 0.12, ball[2]];
        if m.phase < 3 {
            return grasp_and_drag(env, obs, m, 0.0, |g| g);
        }
        match m.phase {
            3 => {
                let to = [front[0], front[1], m.offset[2]];
                if xy_dist(tcp, to) < 0.005 {
                    m.phase = 4;
                    m.count = 0;
                }
                toward(tcp, to, 1.0)
            }
            4 => {
                m.count += 1;
                if m.count > 10 {
                    m.phase = 5;
                }
                toward(tcp, tcp, -1.0)
            }
            5 => {
                let up = [tcp[0], tcp[1], ball[2] + 0.08];
                if (tcp[2] - up[2]).abs() < 0.01 {
                    m.phase = 6;
                }
                toward(tcp, up, -1.0)
            }
            6 => {
                let above = [ball[0], ball[1] - 0.06, ball[2] + 0.08];
                if xy_dist(tcp, above) < 0.005 {
                    m.phase = 7;
                }
                toward(tcp, above, 1.0)
            }
            7 => {
                let behind = [ball[0], ball[1] - 0.06, ball[2]];
                if (tcp[2] - behind[2]).abs() < 0.01 {
                    m.phase = 8;
                }
                toward(tcp, behind, 1.0)
            }
            _ => {
                let a = toward(tcp, [goal[0], goal[1] + 0.05, ball[2]], 1.0);
                let n = (a[0] * a[0] + a[1] * a[1]).sqrt().max(1e-9);
                let k = (0.2 / n).min(1.0);
                [a[0] * k, a[1] * k, a[2], 1.0]
            }
        }
    });
}

/// The mug (a cylinder 0.066 m high on the table) is grasped 0.035 m up and dragged in
/// under the machine's spout.
#[test]
fn coffee_push_oracle() {
    check(MetaWorldTask::CoffeePush, |env, obs, m| {
        grasp_and_drag(env, obs, m, 0.035, |g| g)
    });
}

/// The mug is grasped under the spout and dragged out to the goal.
#[test]
fn coffee_pull_oracle() {
    check(MetaWorldTask::CoffeePull, |env, obs, m| {
        grasp_and_drag(env, obs, m, 0.035, |g| g)
    });
}

/// Grasp the stick 0.02 m behind its centre (`grip_x`), lift it to `height`, line it up
/// with `aim` in y, then move it along +x to `aim`'s x (the caller's last phase takes over
/// from phase 5).
fn stick_to(env: &MetaWorld, obs: &[f64], m: &mut Memory, height: f64, aim: [f64; 3]) -> [f64; 4] {
    let tcp = env.tcp();
    let grasp = add(View(obs).obj(), [-0.02, 0.0, 0.0]);
    if let Some(a) = Grasp::over(grasp, 0.1, 15).step(tcp, m) {
        return a;
    }
    match m.phase {
        3 => {
            // Up, and in y in front of the aim point, still short of it in x.
            let to = [tcp[0].min(aim[0] - 0.15), aim[1], height];
            if norm(sub(tcp, to)) < 0.01 {
                m.phase = 4;
            }
            toward(tcp, to, 1.0)
        }
        _ => {
            let to = [aim[0], aim[1], height];
            if (tcp[0] - to[0]).abs() < 0.01 {
                m.phase = 5;
            }
            toward(tcp, to, 1.0)
        }
    }
}

/// The second object's point, observed at 11..14 (the thermos).
fn second(obs: &[f64]) -> [f64; 3] {
    [obs[11], obs[12], obs[13]]
}

/// Hold the stick 0.06 m up (its tip 0.07 m ahead of the fingers), line it up with the
/// thermos in y and drive it along +x towards the point 0.12 m short of the thermos' point:
/// the tip meets the thermos' side and, as the aim moves with the thermos, keeps pushing
/// it along +x (once at the aim, towards the goal).
#[test]
fn stick_push_oracle() {
    check(MetaWorldTask::StickPush, |env, obs, m| {
        let thermos = second(obs);
        let goal = View(obs).goal();
        let a = stick_to(env, obs, m, 0.06, [thermos[0] - 0.12, thermos[1], 0.06]);
        if m.phase < 5 {
            return a;
        }
        let tcp = env.tcp();
        toward(tcp, [goal[0] - 0.05, goal[1], 0.06], 1.0)
    });
}

/// Grasp the ball as pick-place's puck, lift it to 0.35 m, carry it over the hoop's goal
/// site and lower it to 0.3 m (the height the task wants it at).
#[test]
fn basketball_oracle() {
    check(MetaWorldTask::Basketball, |env, obs, m| {
        let tcp = env.tcp();
        let goal = View(obs).goal();
        if m.phase < 3 {
            return puck(env, obs, m, true);
        }
        Carry {
            height: 0.35,
            risen: tcp[2] > 0.33,
            via: [goal[0], goal[1], 0.35],
            via_tol: 0.01,
            via_xy: true,
            dest: [goal[0], goal[1], 0.3],
        }
        .step(tcp, m)
    });
}

/// The start bin's centre in y (m).
const BIN_START_Y: f64 = 0.7;

/// Grasp the cube in the start bin from above, lift it clear of the bins' walls (0.06 m
/// high), carry it over the goal bin and lower it to its floor.
#[test]
fn bin_picking_oracle() {
    check(MetaWorldTask::BinPicking, |env, obs, m| {
        let tcp = env.tcp();
        let v = View(obs);
        // Within 0.035 m of the start bin's centre line in y: the open fingers (along y)
        // would otherwise catch the bin's wall next to a cube that lies at it.
        let obj = v.obj();
        let cube = [obj[0], obj[1].min(BIN_START_Y + 0.035), obj[2]];
        let goal = v.goal();
        Grasp::over(cube, 0.12, 15).step(tcp, m).unwrap_or_else(|| {
            Carry {
                height: 0.15,
                risen: tcp[2] > 0.14,
                via: [goal[0], goal[1], 0.15],
                via_tol: 0.01,
                via_xy: true,
                dest: [goal[0], goal[1], 0.03],
            }
            .step(tcp, m)
        })
    });
}

/// Grasp the stick, lift it to the handle's height (0.132 m), line it up with the
/// insertion point in y, slide it in along +x until its end is 0.04 m past the handle,
/// then drag the thermos (the fingers push the handle's upper bar along +x, the stick pulls
/// its outer bar along −y) until the handle is over the goal.
#[test]
fn stick_pull_oracle() {
    check(MetaWorldTask::StickPull, |env, obs, m| {
        let handle = second(obs);
        let goal = View(obs).goal();
        let end = env
            .sim()
            .site_pos(env.sim().site_id("stick_end").expect("stick end site"));
        let tcp = env.tcp();
        // The stick's end leads the TCP by this much once grasped.
        let lead = end[0] - tcp[0];
        if m.phase < 5 {
            let aim = [handle[0] + 0.04 - lead.max(0.0), handle[1], handle[2]];
            return stick_to(env, obs, m, handle[2], aim);
        }
        let to = [goal[0] + (tcp[0] - handle[0]), goal[1], handle[2]];
        toward(tcp, to, 1.0)
    });
}

/// Push the door's lock bar down about its hinge (axis y, at the `lock_link` body, 0.118 m
/// in front of and 0.061 m above the door body; the angle θ turns the bar's +x end
/// downwards): the closed fingers come in from the front, 0.05 m above the point 0.07 m
/// out along the level bar, then keep pushing towards a point ahead on the arc.
#[test]
fn door_lock_oracle() {
    check(MetaWorldTask::DoorLock, |env, _, m| {
        const R: f64 = 0.07;
        let tcp = env.tcp();
        let hinge = env.episode().obj_init;
        let theta = env.object_joint();
        // The point `back` behind the bar at angle `th`, against its motion.
        let on_bar = |th: f64, back: f64| {
            [
                hinge[0] + R * th.cos() - back * th.sin(),
                hinge[1] - 0.024,
                hinge[2] - R * th.sin() + back * th.cos(),
            ]
        };
        let start = on_bar(theta, 0.05);
        let front = [start[0], hinge[1] - 0.15, start[2]];
        let last = on_bar(theta + 0.35, 0.01);
        waypoints(tcp, &[(front, 0.01), (start, 0.01)], last, 1.0, m)
    });
}

/// The lock bar hangs down from its hinge (0.09 m long) and the door (`door_link`) stops
/// the hand while the fingertips are still 0.04 m in front of the hinge, at the bar's
/// front face, so the hand itself pushes: the hand body comes
/// in low (0.12 m under the hinge, 0.06 m in front of it, 0.05 m in −x of the bar) and
/// sweeps along +x under the hinge; the bar's lower end rides up on it.
#[test]
fn door_unlock_oracle() {
    check(MetaWorldTask::DoorUnlock, |env, obs, m| {
        let hand = [obs[0], obs[1], obs[2]];
        let hinge = env.episode().obj_init;
        let start = [hinge[0] - 0.05, hinge[1] - 0.06, hinge[2] - 0.12];
        let front = [start[0], hinge[1] - 0.15, start[2]];
        let last = [hinge[0] + 0.1, start[1], start[2] + 0.01];
        waypoints(hand, &[(front, 0.01), (start, 0.01)], last, 1.0, m)
    });
}

/// The lid's handle is a bar along x, 0.082 m above the lid's body (the observed object):
/// grasp it across (the fingers close along y), lift the lid clear of the box's walls,
/// carry it over the box and lower it until its body reaches the goal.
#[test]
fn box_close_oracle() {
    check(MetaWorldTask::BoxClose, |env, obs, m| {
        let tcp = env.tcp();
        let v = View(obs);
        let lid = v.obj();
        let handle = add(lid, [0.0, 0.0, 0.082]);
        let grip_at = add(handle, [0.0, 0.0, -0.02]);
        let goal = v.goal();
        let grasp = Grasp {
            above: add(handle, [0.0, 0.0, 0.1]),
            keep: Some(sub(tcp, lid)),
            ..Grasp::over(grip_at, 0.0, 15)
        };
        if let Some(a) = grasp.step(tcp, m) {
            return a;
        }
        Carry {
            height: 0.35,
            risen: lid[2] > 0.2,
            via: add(add(goal, m.offset), [0.0, 0.0, 0.1]),
            via_tol: 0.01,
            via_xy: true,
            dest: add(goal, m.offset),
        }
        .step(tcp, m)
    });
}

/// The plug sticks out of its socket along +x: grasp it at its observed end from above
/// (the fingers close along y), then pull it along +x past the goal.
#[test]
fn peg_unplug_side_oracle() {
    check(MetaWorldTask::PegUnplugSide, |env, obs, m| {
        let tcp = env.tcp();
        let v = View(obs);
        let end = v.obj();
        Grasp::over(end, 0.1, 15)
            .step(tcp, m)
            .unwrap_or_else(|| toward(tcp, add(v.goal(), [0.05, 0.0, 0.0]), 1.0))
    });
}

/// As pick-place: grasp the block, lift it above the shelf's board (0.25 m), then carry it
/// at that height into the shelf to the goal.
#[test]
fn shelf_place_oracle() {
    check(MetaWorldTask::ShelfPlace, |env, obs, m| {
        let tcp = env.tcp();
        let goal = View(obs).goal();
        if m.phase < 3 {
            return puck(env, obs, m, true);
        }
        Carry {
            height: goal[2] + 0.04,
            risen: tcp[2] > goal[2] + 0.02,
            via: [goal[0], goal[1] - 0.2, goal[2] + 0.04],
            via_tol: 0.02,
            via_xy: false,
            dest: add(goal, [0.0, 0.0, 0.01]),
        }
        .step(tcp, m)
    });
}

/// The hammer lies along x with its heavy head at +0.16 m: grasp the handle across, near
/// the head (0.09 m out, close to the centre of mass), lift it to the nail's height with
/// the head's +y face 0.08 m in front of the nail (site `goal` − 0.11 in y is the nail's
/// head), then press the nail in along +y.
#[test]
fn hammer_oracle() {
    check(MetaWorldTask::Hammer, |env, obs, m| {
        let tcp = env.tcp();
        let v = View(obs);
        let hammer = v.obj();
        let goal = v.goal();
        let grip_at = add(hammer, [0.09, 0.0, 0.0]);
        let grasp = Grasp {
            keep: Some(sub(tcp, hammer)),
            ..Grasp::over(grip_at, 0.1, 15)
        };
        if let Some(a) = grasp.step(tcp, m) {
            return a;
        }
        match m.phase {
            3 => {
                // The head's centre 0.19 m in front of the goal (its face 0.07 m ahead).
                let ready = add([goal[0] - 0.16, goal[1] - 0.19, goal[2]], m.offset);
                if norm(sub(tcp, ready)) < 0.01 {
                    m.phase = 4;
                }
                toward(tcp, ready, 1.0)
            }
            _ => {
                let mut a = toward(tcp, add([goal[0] - 0.16, goal[1], goal[2]], m.offset), 1.0);
                a[1] = a[1].min(0.5);
                a
            }
        }
    });
}

/// Lever-pull asks for the lever turned up to vertical (−θ within π/24 of π/2), while the
/// v3 model limits its hinge (`LeverAxis`) to [0, 1.57] rad, i.e. downwards. The limit is
/// a soft constraint (default solref/solimp) and the lever's contacts are stiffer (solimp
/// 0.99, solref 0.01), so the hand pushing the handle up drives the hinge far past its
/// lower limit: the hand's "shoulder" (hand + (0, 0.055, 0.07), where the reward wants it)
/// goes under the handle from the front, then the hand rises and follows the handle's
/// arc towards the goal above the hinge, 0.07 m under and 0.055 m in front of it.
fn lift_lever(_env: &MetaWorld, obs: &[f64], m: &mut Memory) -> [f64; 4] {
    let hand = [obs[0], obs[1], obs[2]];
    let handle = View(obs).obj();
    let under = add(handle, [0.0, -0.055, -0.07]);
    // In front, within the hand's bounds (y ≥ 0.4).
    let front = [under[0], (under[1] - 0.12).max(0.42), under[2]];
    let last = add(under, [0.0, 0.03, 0.3]);
    waypoints(hand, &[(front, 0.01), (under, 0.015)], last, 1.0, m)
}

#[test]
fn lever_pull_oracle() {
    check(MetaWorldTask::LeverPull, lift_lever);
}

/// The lever-pull model's hinge is limited to [0, 1.57] rad (the success lies at −π/2):
/// the oracle's success relies on MuJoCo's soft limit giving way, which this records.
#[test]
fn lever_pull_succeeds_beyond_the_hinge_limit() {
    let env =
        MetaWorld::new(&MetaWorldConfig::new(MetaWorldTask::LeverPull), 0).expect("task builds");
    let model = env.sim().model();
    let id = model
        .name_to_id(mujoco_rs::prelude::MjtObjBase::mjOBJ_JOINT, "LeverAxis")
        .expect("lever joint");
    assert!(model.jnt_limited()[id], "the hinge is limited");
    let [lo, hi] = model.jnt_range()[id];
    assert!(lo == 0.0 && (hi - 1.57).abs() < 1e-12, "range {lo}..{hi}");
    let succeeds_at = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI / 24.0;
    assert!(succeeds_at < lo, "success needs −θ ≥ {}", -succeeds_at);
}

/// Grasp the nut's handle at its end (the observed point, 0.13 m out along +x from the
/// ring) from above, across the handle, then lift straight up: the ring slides off the
/// peg.
fn grasp_nut(env: &MetaWorld, obs: &[f64], m: &mut Memory) -> Option<[f64; 4]> {
    let tcp = env.tcp();
    let end = View(obs).obj();
    Grasp {
        tol: 0.006,
        keep: Some(sub(tcp, end)),
        ..Grasp::over(end, 0.1, 15)
    }
    .step(tcp, m)
}

#[test]
fn disassemble_oracle() {
    check(MetaWorldTask::Disassemble, |env, obs, m| {
        grasp_nut(env, obs, m).unwrap_or_else(|| {
            let tcp = env.tcp();
            let mut a = toward(tcp, [tcp[0], tcp[1], 0.35], 1.0);
            a[2] = a[2].min(0.5);
            a
        })
    });
}

/// Grasp the nut's handle as for disassemble, lift the ring above the peg, carry it so the
/// ring's centre (0.13 m in −x of the handle's end) is over the peg's top (the goal), then
/// lower it over the peg.
#[test]
fn assembly_oracle() {
    check(MetaWorldTask::Assembly, |env, obs, m| {
        if let Some(a) = grasp_nut(env, obs, m) {
            return a;
        }
        let tcp = env.tcp();
        let goal = View(obs).goal();
        let over = add(add(goal, [0.13, 0.0, 0.0]), m.offset);
        Carry {
            height: 0.22,
            risen: tcp[2] > 0.2,
            via: add(over, [0.0, 0.0, 0.1]),
            via_tol: 0.005,
            via_xy: false,
            dest: add(over, [0.0, 0.0, -0.05]),
        }
        .step(tcp, m)
    });
}
