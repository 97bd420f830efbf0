"""DiscreteSAC vs MaskablePPO vs DQN on the synthetic grounding task, and DiscreteSAC update timings.

    python -m benchmarks.synthetic_grounding --json            # training comparison + timings
    python -m benchmarks.synthetic_grounding --timing-only --json

All three algorithms get the same environment-step budget and are evaluated with deterministic actions on
the same fixed evaluation scenes. DQN cannot use action masks: it trains on the same task where a padded
index counts as a failed pick (reward -1, one pick used), so it must learn the mask from the observation.
Success = a matching object grasped within the pick limit (5); first-pick success is reported beside it
because a random valid policy already succeeds often within 5 picks (its rate is printed too).

DiscreteSAC runs with the VLG fusion at ``--width`` (64 by default, to fit a shared 2-core CPU) and,
by default, with the grasp position NeRF-encoded for the queries as it is for the keys
(``query_position_encoding``); ``--no-query-pe`` trains the paper's plain query MLP instead, which learns the
grasp-to-box association far more slowly here. The update timings use the library defaults at the real
env's padded sizes (batch 64, N_max 20, K_max 100, D ``--timing-dim``) for each ``--timing-widths``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from sb3_contrib import MaskablePPO
from stable_baselines3 import DQN
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv
from tqdm import tqdm

from benchmarks.common import RESULTS
from vlgrasp_agents.common.synthetic import SyntheticGroundingEnv
from vlgrasp_agents.sac import DiscreteSAC
from vlgrasp_env.atomic import write_json_atomic
from vlgrasp_env.rollout import rollout

NAME = "synthetic_grounding"

ALGOS = ("sac", "ppo", "dqn")


def make_env(invalid_action: str = "raise", **kwargs: Any) -> SyntheticGroundingEnv:
    return SyntheticGroundingEnv(invalid_action=invalid_action, **kwargs)


def evaluate(
    act: Callable[[dict[str, np.ndarray], SyntheticGroundingEnv], int],
    episodes: int,
    seed: int,
    invalid_action: str = "raise",
) -> dict[str, float]:
    """Run ``episodes`` fixed scenes (seeds seed..seed+episodes-1) with a greedy policy ``act``."""
    env = make_env(invalid_action)
    wins = first = 0
    picks_in_wins: list[int] = []
    every = lambda _obs: np.ones(1, dtype=bool)  # noqa: E731 (the synthetic task always has a pick)
    for ep in range(episodes):
        played = rollout(env, lambda obs, _mask: act(obs, env), seed=seed + ep, mask=every)
        picks, won = played.steps, played.success
        wins += int(won)
        first += int(won and picks == 1)
        if won:
            picks_in_wins.append(picks)
    return {
        "success_rate": wins / episodes,
        "first_pick_success_rate": first / episodes,
        "mean_picks_in_successes": float(np.mean(picks_in_wins)) if picks_in_wins else float("nan"),
    }


def greedy(model: BaseAlgorithm, kind: str) -> Callable[[dict[str, np.ndarray], SyntheticGroundingEnv], int]:
    def act(obs: dict[str, np.ndarray], env: SyntheticGroundingEnv) -> int:
        if kind == "ppo":
            action, _ = model.predict(obs, deterministic=True, action_masks=env.action_masks())  # type: ignore[call-arg]
        else:
            action, _ = model.predict(obs, deterministic=True)
        return int(action)

    return act


class UpdateTimer:
    """Wraps ``model.train`` to record seconds per gradient update (median reported)."""

    def __init__(self, model: BaseAlgorithm, updates_per_call: Callable[[dict[str, Any]], int]) -> None:
        self.samples: list[float] = []
        original = model.train

        def timed(*args: Any, **kwargs: Any) -> None:
            start = time.perf_counter()
            original(*args, **kwargs)
            n = max(updates_per_call(kwargs), 1)
            self.samples.append((time.perf_counter() - start) / n)

        model.train = timed  # type: ignore[method-assign]


class EvalCurve(BaseCallback):
    """Greedy evaluation every ``every`` env steps; stops nothing, only records the curve."""

    def __init__(
        self, kind: str, every: int, episodes: int, seed: int, invalid_action: str, bar: tqdm
    ) -> None:
        super().__init__()
        self.kind, self.every, self.episodes, self.seed = kind, every, episodes, seed
        self.invalid_action, self.bar = invalid_action, bar
        self.curve: list[dict[str, float]] = []
        self._next = every

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        if self.num_timesteps >= self._next:
            self._next += self.every
            self.record()
        return True

    def record(self) -> None:
        stats = evaluate(greedy(self.model, self.kind), self.episodes, self.seed, self.invalid_action)
        self.curve.append({"steps": int(self.num_timesteps), **stats})
        self.bar.set_postfix(success=f"{stats['success_rate']:.2f}")


def build(
    kind: str, seed: int, width: int, n_envs: int, sac_options: dict[str, Any] | None = None
) -> tuple[BaseAlgorithm, str, UpdateTimer]:
    """The three contenders with their settings (printed in the result)."""
    invalid = "fail" if kind == "dqn" else "raise"
    sac_options = sac_options or {}
    env = DummyVecEnv([lambda: make_env(invalid) for _ in range(n_envs)])
    env.seed(seed)
    model: BaseAlgorithm
    if kind == "sac":
        model = DiscreteSAC(
            "VLGPolicy",
            env,
            learning_rate=sac_options.get("learning_rate", 3e-4),
            learning_starts=500,
            batch_size=64,
            train_freq=sac_options.get("train_freq", 4),
            gradient_steps=1,
            target_entropy_ratio=sac_options.get("target_entropy_ratio", 0.5),
            policy_kwargs={
                "fusion_kwargs": {
                    "width": width,
                    "heads": 4,
                    "query_position_encoding": sac_options.get("query_position_encoding", False),
                    "owner_attention": sac_options.get("owner_attention", False),
                },
                "net_arch": [width],
            },
            seed=seed,
            device="cpu",
        )
        timer = UpdateTimer(model, lambda kw: int(kw.get("gradient_steps", 1)))
    elif kind == "ppo":
        model = MaskablePPO("MultiInputPolicy", env, n_steps=1024, batch_size=64, seed=seed, device="cpu")
        ppo = model

        def ppo_updates(_: dict[str, Any]) -> int:
            return ppo.n_epochs * (ppo.n_steps * ppo.n_envs // ppo.batch_size)

        timer = UpdateTimer(model, ppo_updates)
    elif kind == "dqn":
        model = DQN(
            "MultiInputPolicy",
            env,
            buffer_size=20_000,
            learning_starts=500,
            batch_size=64,
            train_freq=4,
            exploration_fraction=0.3,
            seed=seed,
            device="cpu",
        )
        timer = UpdateTimer(model, lambda kw: int(kw.get("gradient_steps", 1)))
    else:
        raise ValueError(f"unknown algorithm {kind!r}; choose from {ALGOS}")
    return model, invalid, timer


def train_and_eval(
    kind: str,
    steps: int,
    seed: int,
    width: int,
    eval_every: int,
    eval_episodes: int,
    sac_options: dict[str, Any] | None = None,
) -> dict[str, Any]:
    model, invalid, timer = build(kind, seed, width, n_envs=1, sac_options=sac_options)
    start = time.perf_counter()
    with tqdm(total=steps, desc=kind, unit="step") as bar:
        curve = EvalCurve(kind, eval_every, eval_episodes, seed=10_000, invalid_action=invalid, bar=bar)
        model.learn(steps, callback=curve)
    wall = time.perf_counter() - start
    final = evaluate(greedy(model, kind), eval_episodes, seed=10_000, invalid_action=invalid)
    reached = [p["steps"] for p in curve.curve if p["success_rate"] >= 0.95]
    return {
        "algorithm": type(model).__name__,
        "env_steps": int(model.num_timesteps),
        **final,
        "steps_to_95pct_success": reached[0] if reached else None,
        "median_update_s": float(np.median(timer.samples)) if timer.samples else None,
        "updates_timed": len(timer.samples),
        "wall_s": wall,
        "curve": curve.curve,
        "invalid_actions": "masked" if kind != "dqn" else "penalised as a failed pick (no masks in DQN)",
    }


def time_updates(
    width: int, repeats: int, n_max: int, k_max: int, dim: int, batch: int, seed: int
) -> dict[str, Any]:
    """Median seconds of one DiscreteSAC gradient update at the real env's padded sizes."""
    env = make_env(
        max_boxes=n_max,
        max_grasps=k_max,
        n_objects=(n_max // 2, n_max),
        grasps_per_object=(2, k_max // n_max),
        stray_grasps=(0, 0),
        feature_dim=dim,
    )
    model = DiscreteSAC(
        "VLGPolicy",
        env,
        learning_starts=batch * 2,
        batch_size=batch,
        policy_kwargs={"fusion_kwargs": {"width": width}},
        seed=seed,
        device="cpu",
    )
    model.learn(batch * 2)  # warm-up only: fills the buffer, no update yet
    model.train(1, batch)
    samples = []
    for _ in tqdm(range(repeats), desc=f"update timing width {width}", unit="update"):
        start = time.perf_counter()
        model.train(1, batch)
        samples.append(time.perf_counter() - start)
    params = sum(p.numel() for p in model.policy.parameters() if p.requires_grad)
    return {
        "width": width,
        "batch": batch,
        "n_max": n_max,
        "k_max": k_max,
        "feature_dim": dim,
        "median_update_s": float(np.median(samples)),
        "p10_update_s": float(np.percentile(samples, 10)),
        "p90_update_s": float(np.percentile(samples, 90)),
        "repeats": repeats,
        "trainable_parameters": int(params),
    }


def random_baseline(episodes: int) -> dict[str, float]:
    rng = np.random.default_rng(0)
    return evaluate(lambda obs, env: int(rng.choice(np.flatnonzero(env.action_masks()))), episodes, 10_000)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--steps", type=int, default=20_000, help="environment steps per algorithm")
    ap.add_argument("--algos", default=",".join(ALGOS), help=f"comma-separated subset of {ALGOS}")
    ap.add_argument("--width", type=int, default=64, help="fusion width of the trained DiscreteSAC")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sac-lr", type=float, default=3e-4, help="DiscreteSAC learning rate")
    ap.add_argument("--sac-train-freq", type=int, default=4, help="env steps per DiscreteSAC update")
    ap.add_argument("--target-entropy-ratio", type=float, default=0.5)
    ap.add_argument(
        "--query-pe",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="NeRF-encode grasp positions for the queries too (--no-query-pe: the paper's query MLP)",
    )
    ap.add_argument(
        "--owner-attention",
        action="store_true",
        help="each grasp attends only to the box the box-grasp map gives it (an option beyond the paper)",
    )
    ap.add_argument("--eval-every", type=int, default=2_500)
    ap.add_argument("--eval-episodes", type=int, default=200)
    ap.add_argument("--timing-only", action="store_true", help="only the update timings")
    ap.add_argument("--no-timing", action="store_true", help="skip the update timings")
    ap.add_argument("--timing-widths", default="512,256")
    ap.add_argument("--timing-repeats", type=int, default=15)
    ap.add_argument("--timing-dim", type=int, default=512, help="D of box/text features for the timings")
    ap.add_argument(
        "--threads",
        type=int,
        default=1,
        help="torch threads (1: on a shared 2-core machine more threads spin-wait)",
    )
    ap.add_argument(
        "--out", type=Path, default=None, help="default: results/<name>.json (_timing with --timing-only)"
    )
    args = ap.parse_args(argv)
    algos = [a for a in args.algos.split(",") if a]
    bad = [a for a in algos if a not in ALGOS]
    if bad:
        ap.error(f"--algos: unknown {bad}; valid: {list(ALGOS)}")
    if args.steps < 1 or args.eval_every < 1 or args.eval_episodes < 1 or args.timing_repeats < 1:
        ap.error("--steps, --eval-every, --eval-episodes and --timing-repeats must be >= 1")
    args.algos = algos
    if args.out is None:
        args.out = RESULTS / (f"{NAME}_timing.json" if args.timing_only else f"{NAME}.json")
    try:
        args.timing_widths = [int(w) for w in args.timing_widths.split(",") if w]
    except ValueError:
        ap.error(f"--timing-widths must be comma-separated integers, got {args.timing_widths!r}")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.threads:
        th.set_num_threads(args.threads)
    result: dict[str, Any] = {
        "benchmark": NAME,
        "machine": {
            "cpu_count": os.cpu_count(),
            "torch_threads": th.get_num_threads(),
            "python": platform.python_version(),
        },
        "settings": {
            "steps": args.steps,
            "width": args.width,
            "seed": args.seed,
            "eval_episodes": args.eval_episodes,
        },
        "note": "timings on a shared CPU machine are noisy; medians reported",
    }
    sac_options = {
        "learning_rate": args.sac_lr,
        "train_freq": args.sac_train_freq,
        "target_entropy_ratio": args.target_entropy_ratio,
        "query_position_encoding": args.query_pe,
        "owner_attention": args.owner_attention,
    }
    result["settings"]["sac"] = sac_options
    if not args.timing_only:
        result["random_valid_policy"] = random_baseline(args.eval_episodes)
        result["algorithms"] = {
            kind: train_and_eval(
                kind, args.steps, args.seed, args.width, args.eval_every, args.eval_episodes, sac_options
            )
            for kind in args.algos
        }
        sac = result["algorithms"].get("sac")
        if sac is not None:
            result["sac_meets_95pct_within_20k"] = bool(
                sac["success_rate"] >= 0.95 and sac["env_steps"] <= 20_000
            )
    if not args.no_timing:
        result["update_timing"] = [
            time_updates(
                w, args.timing_repeats, n_max=20, k_max=100, dim=args.timing_dim, batch=64, seed=args.seed
            )
            for w in args.timing_widths
        ]
    write_json_atomic(args.out, result)
    if args.json:
        print(json.dumps(result))
    else:
        print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
