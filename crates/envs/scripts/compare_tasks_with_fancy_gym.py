"""Hopper jump, beer pong and table tennis: fancy_gym 0.3.0's own environment classes
against this crate's `rollout` example, with fixed contexts and fixed actions
(`a_t,k = s · sin(0.1 t + 0.7 k)`), step-based forms (no movement primitives).

Needs `mujoco==3.17.0 gymnasium numpy` and the fancy_gym 0.3.0 sources (MIT) unpacked at
FANCY_GYM_SRC (default: the workspace's .downloads/fancy_gym_src). Only the environment
modules are imported, with their model folders pointed at the workspace's assets.

    cargo build -p bbrl-envs --example rollout
    python compare_tasks_with_fancy_gym.py [path/to/rollout]

Prints, per task, the largest absolute differences of the reset observation, the
observations and the rewards, and both returns.
"""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

import mujoco
import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
SRC = os.environ.get("FANCY_GYM_SRC", os.path.join(ROOT, ".downloads", "fancy_gym_src", "fancy_gym"))
ASSETS = os.environ.get("BBRL_ASSETS_DIR", os.path.join(ROOT, "assets"))
MODULES = [("hopper_jump", ["hopper_jump.py"]), ("beerpong", ["beerpong.py"]),
           ("table_tennis", ["table_tennis_env.py", "table_tennis_utils.py"])]


def stage():
    tmp = tempfile.mkdtemp()
    for sub, files in MODULES:
        dst = os.path.join(tmp, "fancy_gym", "envs", "mujoco", sub)
        os.makedirs(dst)
        for f in files:
            shutil.copy(os.path.join(SRC, "envs", "mujoco", sub, f), dst)
        os.symlink(os.path.join(ASSETS, sub), os.path.join(dst, "assets"))
        open(os.path.join(dst, "__init__.py"), "w").close()
    for d in ["fancy_gym", "fancy_gym/envs", "fancy_gym/envs/mujoco"]:
        open(os.path.join(tmp, d, "__init__.py"), "w").close()
    sys.path.insert(0, tmp)


def actions(n, dim, scale):
    return [[scale * math.sin(0.1 * t + 0.7 * k) for k in range(dim)] for t in range(n)]


def rollout(env, acts):
    steps = []
    for a in acts:
        o, r, term, trunc, _ = env.step(np.array(a))
        steps.append({"obs": o.tolist(), "reward": float(r)})
        if term or trunc:
            break
    return steps


def references():
    stage()
    from fancy_gym.envs.mujoco.hopper_jump.hopper_jump import HopperJumpEnv
    from fancy_gym.envs.mujoco.beerpong.beerpong import BeerPongEnv, BeerPongEnvStepBasedEpisodicReward
    from fancy_gym.envs.mujoco.table_tennis.table_tennis_env import TableTennisEnv

    out = []
    ctx = [-0.3, -0.1, 0.5, 0.9]
    for task, reward, kwargs in [("hopper_jump", "step_based",
                                  dict(sparse=False, healthy_reward=1.0, contact_weight=0.0, height_weight=3.0)),
                                 ("hopper_jump", "episodic", dict(sparse=True))]:
        env = HopperJumpEnv(**kwargs)
        env.reset(seed=0)
        u = env.unwrapped
        u.goal = np.array([ctx[3], 0.0, 0.0])
        qpos = u.init_qpos.copy()
        qpos[3:6] = ctx[:3]
        u.set_state(qpos, np.zeros_like(u.init_qvel))
        acts = actions(250, 3, 0.9)
        cfg = {"hopper_jump": {"reward": reward}}
        if reward == "episodic":
            cfg["hopper_jump"]["coeffs"] = {"ctrl_cost": 1e-3, "healthy_reward": 2.0, "contact_weight": 2.0,
                                            "height_weight": 10.0, "dist_weight": 3.0, "task_weight": 1.0}
        out.append((f"hopper_jump ({reward})", task, cfg, ctx, u._get_obs().tolist(), acts, rollout(env, acts)))

    cup = [0.3, -2.2]
    for label, cls, n, form in [("beer_pong (300 steps)", BeerPongEnv, 300, "episodic"),
                                ("beer_pong (step-based)", BeerPongEnvStepBasedEpisodicReward, 63, "step_based")]:
        env = cls()
        env.reset(seed=0)
        u = env.unwrapped
        u.model.body("cup_table").pos[:] = [cup[0], cup[1], 0.84]
        mujoco.mj_forward(u.model, u.data)
        acts = actions(n, 7, 0.3)
        cfg = {"beer_pong": {"form": form}}
        out.append((label, "beer_pong", cfg, cup, u._get_obs().tolist(), acts, rollout(env, acts)))

    tctx = [-0.6, 0.2, -0.5, -0.3]
    env = TableTennisEnv(ctxt_dim=4)
    env.reset(seed=0)
    u = env.unwrapped
    u._goal_pos = np.array(tctx[2:])
    for j, v in zip(["tar_x", "tar_y", "tar_z"], [tctx[0], tctx[1], 1.75]):
        u.data.joint(j).qpos = v
    for j, v in zip(["tar_x", "tar_y", "tar_z"], [2.5, 0.0, 0.5]):
        u.data.joint(j).qvel = v
    u.data.qpos[:7] = [0., 0., 0., 1.5, 0., 0., 1.5]
    u.data.qvel[:7] = 0
    mujoco.mj_forward(u.model, u.data)
    acts = actions(350, 7, 0.5)
    reset_obs = u._get_obs().tolist()
    steps = rollout(env, acts)
    out.append(("table_tennis_4d", "table_tennis_4d", None, tctx, reset_obs, acts[:len(steps)], steps))
    return out


def main(binary):
    for label, task, cfg, ctx, reset_obs, acts, ref in references():
        req = {"task": task, "seed": 0, "context": ctx, "actions": acts}
        if cfg is not None:
            default = json.loads(subprocess.run([binary, "--request", "-"], input=json.dumps(dict(req, actions=[])),
                                                capture_output=True, text=True, check=True).stdout)["config"]
            family = next(iter(cfg))
            default[family].update(cfg[family])
            req["config"] = default
        doc = json.loads(subprocess.run([binary, "--request", "-"], input=json.dumps(req), capture_output=True,
                                        text=True, check=True).stdout)
        d0 = max(abs(a - b) for a, b in zip(doc["reset_obs"], reset_obs)) if reset_obs is not None else float("nan")
        dobs = max(max(abs(a - b) for a, b in zip(s["obs"], p["obs"])) for s, p in zip(doc["steps"], ref))
        drew = max(abs(s["reward"] - p["reward"]) for s, p in zip(doc["steps"], ref))
        ret = (sum(s["reward"] for s in doc["steps"]), sum(p["reward"] for p in ref))
        print(f"{label:24s} steps {len(doc['steps'])}/{len(ref)}  reset obs {d0:.1e}  obs {dobs:.1e}  "
              f"reward {drew:.1e}  return {ret[0]:.6f} vs {ret[1]:.6f}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "target", "debug", "examples", "rollout"))
