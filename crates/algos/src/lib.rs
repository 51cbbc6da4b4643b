//! PPO, BBRL-PPO and BBRL-TRPL on burn's ndarray backend.
