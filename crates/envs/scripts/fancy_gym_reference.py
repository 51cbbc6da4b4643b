"""Step-based rollouts of fancy_gym 0.3.0's box pushing and 5-link reacher, with fixed
contexts and actions, for comparison with this crate (`compare_with_fancy_gym.py`).

Needs `mujoco==3.17.0 gymnasium numpy imageio packaging` and the fancy_gym 0.3.0 sources
(MIT) unpacked at FANCY_GYM_SRC (default: the workspace's .downloads/fancy_gym_src).
Only the two environment modules are imported (the package's __init__ would pull in the
movement-primitive stack); their model folders are pointed at the workspace's assets
(box pushing with the `collision="all"` attribute removed, as MuJoCo 3.17 requires).

    python fancy_gym_reference.py OUT.json
"""
import json
import math
import os
import shutil
import sys
import tempfile

import mujoco
import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
SRC = os.environ.get("FANCY_GYM_SRC", os.path.join(ROOT, ".downloads", "fancy_gym_src", "fancy_gym"))
ASSETS = os.environ.get("BBRL_ASSETS_DIR", os.path.join(ROOT, "assets"))


def stage():
    """A minimal copy of the two environment modules, importable without the package."""
    tmp = tempfile.mkdtemp()
    for sub, files in [("box_pushing", ["box_pushing_env.py", "box_pushing_utils.py"]), ("reacher", ["reacher.py"])]:
        dst = os.path.join(tmp, "fancy_gym", "envs", "mujoco", sub)
        os.makedirs(dst)
        for f in files:
            shutil.copy(os.path.join(SRC, "envs", "mujoco", sub, f), dst)
        os.symlink(os.path.join(ASSETS, sub), os.path.join(dst, "assets"))
    for d in ["fancy_gym", "fancy_gym/envs", "fancy_gym/envs/mujoco", "fancy_gym/envs/mujoco/box_pushing",
              "fancy_gym/envs/mujoco/reacher"]:
        open(os.path.join(tmp, d, "__init__.py"), "w").close()
    sys.path.insert(0, tmp)


def actions(n, dim, scale):
    return [[scale * math.sin(0.1 * t + 0.7 * k) for k in range(dim)] for t in range(n)]


def rollout(env, acts):
    steps = []
    for a in acts:
        o, r, term, trunc, _ = env.step(np.array(a))
        steps.append({"obs": o.tolist(), "reward": float(r), "terminated": bool(term), "truncated": bool(trunc)})
    return steps


def main(path):
    stage()
    from fancy_gym.envs.mujoco.box_pushing.box_pushing_env import (
        BoxPushingDense, BoxPushingTemporalSparse, BoxPushingTemporalSpatialSparse)
    from fancy_gym.envs.mujoco.reacher.reacher import ReacherEnv

    out = {}
    ctx = [0.45, -0.2, -0.01, math.sin(0.6), 0.0, 0.0, math.cos(0.6)]
    for name, cls in [("box_pushing_dense", BoxPushingDense),
                      ("box_pushing_temporal_sparse", BoxPushingTemporalSparse),
                      ("box_pushing_temporal_spatial_sparse", BoxPushingTemporalSpatialSparse)]:
        env = cls()
        env.reset(seed=0)
        u = env.unwrapped
        for b in (2, 3):  # target_pos, replan_target_pos: the reference's own target write
            u.model.body_pos[b] = ctx[:3]
            u.model.body_quat[b] = ctx[3:]
        mujoco.mj_forward(u.model, u.data)
        acts = actions(100, 7, 0.8)
        out[name] = {"context": ctx, "reset_obs": u._get_obs().tolist(), "actions": acts,
                     "steps": rollout(env, acts)}

    goal = [0.12, 0.31]
    for name, sparse in [("reacher5d_dense", False), ("reacher5d_sparse", True)]:
        env = ReacherEnv(sparse=sparse, n_links=5, reward_weight=200 if sparse else 1)
        env.reset(seed=0)
        u = env.unwrapped
        qpos = u.init_qpos.copy()
        qpos[-2:] = goal
        qvel = u.init_qvel.copy()
        qvel[-2:] = 0
        u.set_state(qpos, qvel)
        acts = actions(200, 5, 0.9)
        out[name] = {"context": goal, "reset_obs": u._get_obs().tolist(), "actions": acts,
                     "steps": rollout(env, acts)}
    with open(path, "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main(sys.argv[1])
