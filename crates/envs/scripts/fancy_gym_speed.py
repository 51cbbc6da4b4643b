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

    torque_max = np.array([90.0, 90.0, 90.0, 90.0, 12.0, 12.0, 12.0])

    def box_pushing_control(u, a):
        # The environment's own control law, so that both loops simulate the same motion.
        return np.clip(10.0 * a + u.data.qfrc_bias[:7], -torque_max, torque_max)

    rng = np.random.default_rng(1)
    for name, env, steps, control in [
            ("box_pushing_dense", BoxPushingDense(), 100, box_pushing_control),
            ("reacher5d_sparse", ReacherEnv(sparse=True, n_links=5, reward_weight=200), 200, lambda u, a: a)]:
        dim = env.action_space.shape[0]
        acts = rng.uniform(-1, 1, size=(steps, dim))
        episodes = 20
        u = env.unwrapped
        reset_time, env_time, raw_time = 0.0, 0.0, 0.0
        for _ in range(episodes):
            t0 = time.perf_counter()
            env.reset(seed=3)
            t1 = time.perf_counter()
            for a in acts:
                env.step(a)
            t2 = time.perf_counter()
            env.reset(seed=3)
            t3 = time.perf_counter()
            for a in acts:
                u.data.ctrl[:] = control(u, a)
                mujoco.mj_step(u.model, u.data, nstep=u.frame_skip)
            t4 = time.perf_counter()
            reset_time += (t1 - t0) + (t3 - t2)
            env_time += t2 - t1
            raw_time += t4 - t3
        n = episodes * steps
        print(f"{name}: env.step {n / env_time:.0f} steps/s, raw mj_step {n / raw_time:.0f} control steps/s "
              f"(frame skip {u.frame_skip}), reset {1e3 * reset_time / (2 * episodes):.2f} ms")


if __name__ == "__main__":
    main()
