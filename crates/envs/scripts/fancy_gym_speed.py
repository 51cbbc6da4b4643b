"""Step-based throughput of fancy_gym 0.3.0's box pushing and 5-link reacher (one core),
for comparison with this crate's `step_based` bench. Same staging and requirements as
`fancy_gym_reference.py`.

    python fancy_gym_speed.py
"""
import time

import mujoco
import numpy as np

from fancy_gym_reference import stage


def main():
    stage()
    from fancy_gym.envs.mujoco.box_pushing.box_pushing_env import BoxPushingDense
    from fancy_gym.envs.mujoco.reacher.reacher import ReacherEnv

    rng = np.random.default_rng(1)
    for name, env, steps in [("box_pushing_dense", BoxPushingDense(), 100),
                             ("reacher5d_sparse", ReacherEnv(sparse=True, n_links=5, reward_weight=200), 200)]:
        dim = env.action_space.shape[0]
        acts = rng.uniform(-1, 1, size=(steps, dim))
        episodes = 20
        t0 = time.perf_counter()
        for _ in range(episodes):
            env.reset(seed=3)
            for a in acts:
                env.step(a)
        env_rate = episodes * steps / (time.perf_counter() - t0)
        u = env.unwrapped
        t0 = time.perf_counter()
        for _ in range(episodes):
            env.reset(seed=3)
            for a in acts:
                u.data.ctrl[:] = a
                mujoco.mj_step(u.model, u.data, nstep=u.frame_skip)
        raw_rate = episodes * steps / (time.perf_counter() - t0)
        print(f"{name}: env {env_rate:.0f} steps/s, raw mj_step {raw_rate:.0f} control steps/s "
              f"(frame skip {u.frame_skip}), including reset")


if __name__ == "__main__":
    main()
