"""Where the time of a training step goes, and how long each named training config takes end to end.

    python -m benchmarks.train_speed --json [--runs runs/A runs/B ...]

Measured here, in one process at one torch thread: the env's reset and step (native), encoding an
observation (frozen encoder), choosing an action (policy forward) and one SAC update at each preset's width,
batch and grasp count (on a replay buffer filled with observations of the real shapes).

The trainer acts in a child process (env + a policy copy, one episode behind the learner) and validates in
another, while the main process learns (``TrainConfig.actor_process``, on by default); the overlap field
says which mode the default config uses. Per preset:

- acting = episodes x (reset + grasps per episode x (step + encode + act)),
- learning = updates x update time,
- validation = validations x validation cost,
- wall (actor process) = max(acting, learning, (acting + learning + validation) / cores): the three
  overlap, but share ``min(2, cpu_count)`` cores;
- wall (single process) = acting + learning + validation (also reported).

Grasps per episode and validation cost come from the run logs when given, else from the paper's figure
(7,000 grasps in 2,000 episodes). The wall time of each full run given with ``--runs`` is read from its
``summary.json``, with how long each side waited for the other. The 1-minute load average is recorded
beside the timings.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th

from benchmarks.common import publish
from vlgrasp_agents.training.config import GRID_METHOD, PRESETS, TrainConfig, load_config
from vlgrasp_agents.training.curves import read_episodes
from vlgrasp_agents.training.setup import build_model, load_training_encoder, make_training_env
from vlgrasp_env.rollout import Transition, rollout
from vlgrasp_env.task import STAGES

BARS_MIN = {"paper": 90.0, "default": 45.0}
PAPER_GRASPS_PER_EPISODE = 7000 / 2000


def _median(values: Sequence[float]) -> float:
    return float(np.median(values))


def measure_env(config: TrainConfig, episodes: int) -> dict[str, Any]:
    """Median reset, native step, encode and act times in stage I and II with a random valid policy."""
    env = make_training_env(config, load_training_encoder(config))
    padded: Any = env.env  # the FixedSizeObservation wrapper
    native = padded.env
    encoder = env.encoder
    model = build_model(config, env)
    out: dict[str, Any] = {}
    rng = np.random.default_rng(0)
    try:
        for stage in (1, 2):
            resets, steps, encodes, acts = [], [], [], []
            chosen = [0.0]  # when the last action was chosen: a step's time runs from there

            def act(
                raw: dict[str, Any],
                mask: np.ndarray,
                chosen: list[float] = chosen,
                encodes: list[float] = encodes,
                acts: list[float] = acts,
            ) -> int:
                t0 = time.perf_counter()
                obs = encoder.encode_batch([padded.pad(raw)])[0]
                t1 = time.perf_counter()
                model.predict(obs, deterministic=False)
                encodes.append(t1 - t0)
                acts.append(time.perf_counter() - t1)
                action = int(rng.choice(np.flatnonzero(mask)))
                chosen[0] = time.perf_counter()
                return action

            def stepped(_step: Transition, chosen: list[float] = chosen, steps: list[float] = steps) -> None:
                steps.append(time.perf_counter() - chosen[0])

            for episode in range(episodes):
                played = rollout(
                    native, act, seed=50_000 + episode, options={"stage": stage}, on_step=stepped
                )
                resets.append(played.timings["reset_s"])
            out[f"stage{stage}"] = {
                "reset_s": _median(resets),
                "step_s": _median(steps),
                "encode_s": _median(encodes),
                "act_s": _median(acts),
                "episodes": episodes,
                "steps": len(steps),
            }
    finally:
        env.close()
    return out


class _PixelStates(gym.ObservationWrapper):
    """The synthetic task in the in-policy encoder's layout: random crops of real boxes, a random
    instruction embedding (the update's cost depends on shapes, not on what the pixels show)."""

    def __init__(self, env: gym.Env[Any, Any], image_size: int, text_dim: int) -> None:
        super().__init__(env)
        space = dict(env.observation_space.spaces)  # type: ignore[attr-defined]
        n_max = space.pop("box_features").shape[0]
        space.pop("text_feature")
        space["box_crops"] = gym.spaces.Box(0, 255, (n_max, image_size, image_size, 3), np.uint8)
        space["text_embedding"] = gym.spaces.Box(-1.0, 1.0, (text_dim,), np.float32)
        self.observation_space = gym.spaces.Dict(space)
        self._rng = np.random.default_rng(0)
        self._shape = (n_max, image_size, image_size, 3)
        self._text_dim = text_dim

    def observation(self, observation: dict[str, Any]) -> dict[str, Any]:
        out = {k: v for k, v in observation.items() if k not in ("box_features", "text_feature")}
        crops = self._rng.integers(0, 256, self._shape, dtype=np.uint8)
        crops[np.asarray(observation["box_mask"]) <= 0] = 0
        out["box_crops"] = crops
        out["text_embedding"] = self._rng.standard_normal(self._text_dim).astype(np.float32) / 20
        return out


def measure_update(config: TrainConfig, repeats: int) -> float:
    """Median seconds of one SAC update (``gradient_steps`` = 1) at the config's sizes (with
    ``train_encoder``: crops through the encoder inside the policy)."""
    from stable_baselines3.common.logger import configure

    from vlgrasp_agents.common.synthetic import SyntheticGroundingEnv
    from vlgrasp_agents.encoders.embedded import EmbeddedEncoderConfig
    from vlgrasp_agents.encoders.text_tower import MINILM_DIM

    env: gym.Env[Any, Any] = SyntheticGroundingEnv(
        max_boxes=config.max_boxes,
        max_grasps=config.train_grasps,
        n_objects=(min(STAGES[1].objects, config.max_boxes), min(STAGES[2].objects, config.max_boxes)),
        grasps_per_object=(1, max(1, config.train_grasps // 16)),
        stray_grasps=(0, 0),
        feature_dim=512,
    )
    if config.train_encoder:
        env = _PixelStates(env, EmbeddedEncoderConfig().image.input_size, MINILM_DIM)
    elif config.method == GRID_METHOD:  # one whole-image "box" per state, one pixel per grid cell
        env = _PixelStates(env, config.action_cells, MINILM_DIM)
    model = build_model(config.replace(learning_starts=0), env)
    model.set_logger(configure(None, []))

    def first_valid(obs: dict[str, np.ndarray], mask: np.ndarray) -> int:
        return int(np.flatnonzero(mask)[0])

    def add(step: Transition) -> None:
        model.replay_buffer.add(  # type: ignore[union-attr]
            {k: v[None] for k, v in step.observation.items()},  # type: ignore[arg-type]
            {k: v[None] for k, v in step.next_observation.items()},  # type: ignore[arg-type]
            np.array([step.action]),
            np.array([step.reward]),
            np.array([step.done]),
            [{}],
        )

    seed: int | None = 0
    while model.replay_buffer.size() < max(config.batch_size * 2, 64):  # type: ignore[union-attr]
        rollout(env, first_valid, seed=seed, mask=lambda obs: obs["grasp_mask"], on_step=add)
        seed = None
    model.train(1, config.batch_size)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        model.train(1, config.batch_size)
        times.append(time.perf_counter() - t0)
    return _median(times)


def run_log(run: Path) -> dict[str, Any]:
    """Grasps per episode per stage, validation seconds and wall time of a finished (or running) run."""
    episodes = read_episodes(run)
    per_stage = {}
    for stage in (1, 2):
        grasps = episodes["grasps"][episodes["stage"] == stage]
        if grasps.size:
            per_stage[f"stage{stage}_grasps_per_episode"] = float(np.mean(grasps))
    summary_path = run / "summary.json"
    info: dict[str, Any] = {"run": str(run), "episodes_logged": int(episodes["episode"].size), **per_stage}
    if summary_path.is_file():
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
        info.update(
            wall_s=summary["wall_s"],
            wall_min=round(summary["wall_s"] / 60, 1),
            config_method=summary["config"]["method"],
            timings=summary["timings"],
            load_average_start=summary.get("load_average_start"),
            load_average_end=summary.get("load_average_end"),
            actor_process=bool(summary["config"].get("actor_process", False)),
        )
        timings = summary["timings"]
        wall = float(summary["wall_s"])
        acting = sum(float(timings.get(k, 0.0)) for k in ("reset_s", "act_s", "env_step_s"))
        if info["actor_process"]:
            learner_busy = wall - float(timings.get("learner_wait_s", 0.0))
            overlapped = max(0.0, acting + learner_busy - wall)
        else:  # one process: acting and validation are inside the learner's wall time, nothing overlaps
            learner_busy = wall - acting - float(timings.get("validation_s", 0.0))
            overlapped = 0.0
        info["overlap"] = {
            "acting_s": round(acting, 1),
            "learner_busy_s": round(learner_busy, 1),
            "learner_wait_s": timings.get("learner_wait_s", 0.0),
            "actor_wait_s": timings.get("actor_wait_s", 0.0),
            "validation_wait_s": timings.get("validation_wait_s", 0.0),
            # seconds of acting that ran while the learner worked (0 in single-process mode); in actor
            # mode "learner busy" is the wall time less its waits, so it includes logging and checkpoints
            "overlapped_s": round(overlapped, 1),
        }
    return info


def extrapolate(
    config: TrainConfig, env: dict[str, Any], update_s: float, grasps: dict[str, float], validation_s: float
) -> dict[str, Any]:
    """Wall time of a full run of ``config``, in the mode it trains in (see the module docstring)."""
    acting = 0.0
    updates = 0.0
    for stage, episodes in ((1, config.stage1_episodes), (2, config.stage2_episodes)):
        timing = env[f"stage{stage}"]
        per_episode = grasps.get(f"stage{stage}_grasps_per_episode", PAPER_GRASPS_PER_EPISODE)
        steps = episodes * per_episode
        acting += episodes * timing["reset_s"] + steps * (
            timing["step_s"] + timing["encode_s"] + timing["act_s"]
        )
        updates += steps * config.gradient_steps / config.train_freq
    validations = config.total_episodes // config.validation_every if config.validation_every else 0
    learning = updates * update_s
    validating = validations * validation_s
    single = acting + learning + validating
    cores = min(2, os.cpu_count() or 1)
    overlapped = max(acting, learning, (acting + learning + validating) / cores)
    total = overlapped if config.actor_process else single
    return {
        "wall_s": round(total, 1),
        "wall_min": round(total / 60, 1),
        "mode": "actor process" if config.actor_process else "single process",
        "acting_s": round(acting, 1),
        "learning_s": round(learning, 1),
        "validation_s": round(validating, 1),
        "wall_min_single_process": round(single / 60, 1),
        "wall_min_actor_process": round(overlapped / 60, 1),
        "updates": int(updates),
        "update_s": update_s,
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--episodes", type=int, default=6, help="episodes per stage for env timings")
    parser.add_argument("--repeats", type=int, default=7, help="timed updates per preset")
    parser.add_argument("--runs", nargs="*", default=[], help="run folders whose logs to read")
    args = parser.parse_args(argv)
    th.set_num_threads(1)
    load_start = os.getloadavg()[0]
    default = load_config("default")
    env = measure_env(default, args.episodes)
    logs = [run_log(Path(r)) for r in args.runs]
    grasps: dict[str, float] = {}
    validation_s = 0.0
    for log in logs:
        for key in ("stage1_grasps_per_episode", "stage2_grasps_per_episode"):
            if key in log and key not in grasps:
                grasps[key] = log[key]
        timings = log.get("timings")
        if timings and not validation_s and default.validation_every:
            count = max(1, default.total_episodes // default.validation_every)
            validation_s = float(timings["validation_s"]) / count
    presets: dict[str, Any] = {}
    for name in ("default", "paper"):
        config = load_config(name)
        update_s = measure_update(config, args.repeats)
        presets[name] = {
            "width": config.width,
            "batch_size": config.batch_size,
            "train_grasps": config.train_grasps,
            "episodes": config.total_episodes,
            **extrapolate(config, env, update_s, grasps, validation_s),
            "bar_min": BARS_MIN.get(name),
        }
    # the w/o-pretraining row: the default schedule with the encoder trained inside the policy
    in_policy = load_config("default", method="vlg", train_encoder=True)
    in_policy_update_s = measure_update(in_policy, args.repeats)
    frozen_update_s = measure_update(load_config("default", method="vlg"), args.repeats)
    presets["default, --train-encoder"] = {
        "width": in_policy.width,
        "batch_size": in_policy.batch_size,
        "train_grasps": in_policy.train_grasps,
        "episodes": in_policy.total_episodes,
        **extrapolate(in_policy, env, in_policy_update_s, grasps, validation_s),
        "update_over_frozen_encoder": round(in_policy_update_s / frozen_update_s, 2),
    }
    # CLIPORT-Grasp: its own env (8,192 grid grasps per observation, the whole image as pixels)
    # (a policy that learns from scratch mostly fails, so its episodes are counted at the full budget)
    grid = load_config("cliport-grasp")
    grid_env = measure_env(grid, args.episodes)
    grid_update_s = measure_update(grid, args.repeats)
    budget = {f"stage{k}_grasps_per_episode": float(STAGES[k].max_grasps) for k in (1, 2)}
    presets["cliport-grasp"] = {
        "width": grid.width,
        "batch_size": grid.batch_size,
        "train_grasps": grid.train_grasps,
        "episodes": grid.total_episodes,
        "env": grid_env,
        "grasps_per_episode": "the stages' budgets",
        **extrapolate(grid, grid_env, grid_update_s, budget, validation_s),
    }
    result = {
        "benchmark": "train_speed",
        "env": env,
        "overlap": (
            "actor process: a child acts (env + policy one episode behind) and another validates while "
            "the main process learns; wall ~ max(acting, learning, all work / cores)"
            if default.actor_process
            else "none: acting and learning alternate in one process"
        ),
        "presets": presets,
        "runs": logs,
        "grasps_per_episode_source": "run logs" if grasps else "paper (3.5)",
        "load_average_1min": load_start,
        "load_average_1min_end": os.getloadavg()[0],
        "torch_threads": th.get_num_threads(),
        "cpu_count": os.cpu_count(),
        "preset_names": sorted(PRESETS),
    }
    publish("train_speed", result, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
