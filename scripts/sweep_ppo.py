"""The small, recorded hyperparameter sweep that chose the PPO setting (issue 12).

    python scripts/sweep_ppo.py --timesteps 200000 --seed 0 --out runs/sweep \\
        --json docs/ppo_sweep.json

Trains the ``fullstate`` variant (the task fully observed: a working setup must learn it) with a
few PPO settings, one seed each, evaluates every run on 50 seeded episodes (deterministic) and
writes one JSON record per setting. The chosen setting (:func:`baselines.ppo.default_hyper`) is
then used unchanged for every colour-only variant.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SETTINGS: dict[str, dict[str, object]] = {
    # the comparison's former setting: ~20 gradient steps per 1,024 samples, entropy bonus
    "former": {"n_envs": 4, "n_steps": 256, "batch_size": 256, "n_epochs": 5, "ent_coef": 0.01},
    # stable-baselines3's PPO defaults
    "sb3-default": {"n_envs": 1, "n_steps": 2048, "batch_size": 64, "n_epochs": 10,
                    "ent_coef": 0.0},
    # the defaults' rollout size over 4 environments
    "sb3-default-4env": {"n_envs": 4, "n_steps": 512, "batch_size": 64, "n_epochs": 10,
                         "ent_coef": 0.0},
    # the defaults with the former entropy bonus
    "sb3-default-ent0.01": {"n_envs": 1, "n_steps": 2048, "batch_size": 64, "n_epochs": 10,
                            "ent_coef": 0.01},
    # the defaults with a longer horizon and an entropy bonus (the reward is sparse)
    "sb3-gamma0.999-ent0.01": {"n_envs": 1, "n_steps": 2048, "batch_size": 64, "n_epochs": 10,
                               "ent_coef": 0.01, "gamma": 0.999},
}


def main(argv: list[str] | None = None) -> int:
    import torch

    from baselines.harness import evaluate
    from baselines.ppo import Hyper, load_learned, train_ppo

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--env", default="ABoCD-Tiles-v0")
    p.add_argument("--policy", default="fullstate")
    p.add_argument("--timesteps", type=int, default=200_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--settings", help="comma-separated names (default: all)")
    p.add_argument("--shaping", type=float, default=0.0,
                   help="distance_shaping coefficient of the training environment (0: off)")
    p.add_argument("--out", type=Path, default=Path("runs/sweep"))
    p.add_argument("--json", type=Path, default=Path("docs/ppo_sweep.json"))
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    names = args.settings.split(",") if args.settings else list(SETTINGS)
    unknown = [n for n in names if n not in SETTINGS]
    if unknown:
        p.error(f"unknown settings {unknown}; known: {', '.join(SETTINGS)}")
    doc = json.loads(args.json.read_text()) if args.json.exists() else {"runs": {}}
    for name in names:
        hyper = Hyper(**{**Hyper().__dict__, **SETTINGS[name]})
        t0 = time.perf_counter()
        env_kwargs = {"distance_shaping": args.shaping} if args.shaping else None
        key = f"{name}+shaping{args.shaping:g}" if args.shaping else name
        tr = train_ppo(args.env, args.policy, args.timesteps, args.seed, args.out / key,
                       env_kwargs=env_kwargs, hyper=hyper, progress=False)
        pol = load_learned(tr.out_dir, trust=True)
        ev = {}
        for mode, det in (("deterministic", True), ("stochastic", False)):
            m = evaluate(pol, args.env, episodes=args.episodes, seed=10_000, deterministic=det)
            ev[mode] = {k: m.summary()[k] for k in
                        ("satisfaction_rate", "violation_rate", "mean_cycles", "mean_return")}
        doc["runs"][key] = {
            "env_id": args.env, "policy": args.policy, "timesteps": args.timesteps,
            "env_kwargs": env_kwargs or {}, "setting": name,
            "seed": args.seed, "hyper": hyper.to_dict(), "training": tr.summary,
            "evaluation_episodes": args.episodes, "evaluation_seed": 10_000, **ev,
            "wall_time_s": round(time.perf_counter() - t0, 1),
        }  # fmt: skip
        print(key, json.dumps(doc["runs"][key]["deterministic"]), flush=True)
        doc["command"] = "python scripts/sweep_ppo.py " + " ".join(argv or sys.argv[1:])
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(doc, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
