//! The BBRL MuJoCo tasks, their rewards, the black-box episodic wrapper and a parallel rollout executor.
