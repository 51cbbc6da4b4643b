"""Replays the reference rollouts of `fancy_gym_reference.py` with this crate's `rollout`
example and prints the largest differences.

    cargo build -p bbrl-envs --example rollout
    python compare_with_fancy_gym.py REF.json [path/to/rollout]

The sparse box-pushing rewards are compared twice: with the default (paper-era)
coefficients, which differ from 0.3.0's by design, and with 0.3.0's energy weight 0.02
and final joint-speed term, which should agree.
"""
import json
import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))


def main(ref_path, binary):
    ref = json.load(open(ref_path))

    def run(req):
        res = subprocess.run([binary, "--request", "-"], input=json.dumps(req), capture_output=True, text=True,
                             check=True)
        return json.loads(res.stdout)

    fancy_gym_0_3 = {"box_pushing_temporal_sparse": {"energy": 0.02, "final_qvel": 50.0},
                     "box_pushing_temporal_spatial_sparse": {"energy": 0.02}}
    for name, r in ref.items():
        req = {"task": name, "seed": 0, "context": r["context"], "actions": r["actions"]}
        variants = [("default", req)]
        if name in fancy_gym_0_3:
            cfg = run(dict(req, actions=[]))["config"]
            cfg["box_pushing"]["coeffs"].update(fancy_gym_0_3[name])
            variants.append(("0.3.0 coefficients", dict(req, config=cfg)))
        for label, q in variants:
            doc = run(q)
            d0 = max(abs(a - b) for a, b in zip(doc["reset_obs"], r["reset_obs"]))
            dobs = max(max(abs(a - b) for a, b in zip(s["obs"], p["obs"])) for s, p in zip(doc["steps"], r["steps"]))
            drew = max(abs(s["reward"] - p["reward"]) for s, p in zip(doc["steps"], r["steps"]))
            ret = (sum(s["reward"] for s in doc["steps"]), sum(p["reward"] for p in r["steps"]))
            print(f"{name:36s} {label:18s} reset obs {d0:.1e}  obs {dobs:.1e}  reward {drew:.1e}  "
                  f"return {ret[0]:.6f} vs {ret[1]:.6f}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else os.path.join(ROOT, "target", "debug", "examples", "rollout"))
