"""Behaviour cloning of the scripted oracle: the paper's supervised baseline, trained on the same states.

    python -m vlgrasp_agents.training.cloning --run-dir runs/bc [--sequences N] [--epochs 30]

The paper compares RL with a policy trained by supervised learning "with the same amount of successful
action sequences as reinforcement learning". Here the sequences come from the oracle
(:func:`vlgrasp_agents.baselines.oracle.oracle_action`, which knows the targets), played on the RL
curriculum's own episodes (the same seeds, stages and instructions as ``vlgrasp train``). Only the
oracle's successful episodes are kept, until there are ``sequences`` of them. By default that is the
number of successful training episodes of the shipped agent's run. Every state is stored as the frozen
encoder's features, as the replay buffer stores them.

The network is the VLG policy of the training config (fusion and actor). It is trained with
cross-entropy between its masked grasp distribution and the oracle's grasp. The policy is checked on the
validation scenes every ``validate_every`` epochs, and the best one is kept as ``best_policy.pt``, as
training does. The test arrangements are never used. The run folder holds the config, the
demonstrations' summary, ``validation.csv``, ``best_policy.pt``, ``final_policy.pt`` and
``summary.json``.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from tqdm.auto import tqdm

from vlgrasp_agents.encoders.base import VisionLanguageEncoder
from vlgrasp_agents.encoders.observation import ObservationEncoder
from vlgrasp_agents.evaluation import EvaluationReport, finite_or_none, run_episode
from vlgrasp_agents.sac.agent import SACGraspAgent
from vlgrasp_agents.training.config import ConfigError, TrainConfig, load_config
from vlgrasp_agents.training.logs import VALIDATION_COLUMNS
from vlgrasp_agents.training.setup import (
    build_model,
    episode_seed,
    load_training_encoder,
    make_native_env,
    make_training_env,
    training_encoder_sha256,
    validation_seeds,
)
from vlgrasp_agents.training.trainer import _load_average
from vlgrasp_env.atomic import write_json_atomic
from vlgrasp_env.fingerprint import env_fingerprint
from vlgrasp_env.rollout import Transition, rollout
from vlgrasp_env.wrappers import pad_observation


@dataclass(frozen=True)
class CloningConfig:
    """How many sequences to imitate and how to fit them."""

    #: Successful oracle sequences to collect (0: the shipped agent's successful training episodes).
    sequences: int = 0
    epochs: int = 30
    batch_size: int = 64
    learning_rate: float = 3e-4
    validate_every: int = 10
    seed: int = 0


@dataclass
class Demonstrations:
    """Encoded states and the oracle's grasp index in each, from successful episodes only."""

    states: list[dict[str, np.ndarray]]
    actions: list[int]
    sequences: int
    episodes: int
    oracle_successes: int

    def summary(self) -> dict[str, Any]:
        return {
            "sequences": self.sequences,
            "states": len(self.states),
            "episodes_played": self.episodes,
            "oracle_success_rate": self.oracle_successes / max(1, self.episodes),
        }


def shipped_successes() -> int:
    """Successful training episodes of the shipped agent's run (what RL learned from)."""
    from vlgrasp_agents.agents import default_agent_info

    count = default_agent_info().get("training", {}).get("successful_episodes")
    if not isinstance(count, int) or count < 1:
        raise ValueError(
            "the shipped agent's record has no successful_episodes count; pass --sequences N "
            "(the number of successful episodes of the RL run to match)"
        )
    return count


def collect(
    config: TrainConfig, sequences: int, encoder: VisionLanguageEncoder, progress: bool = True
) -> Demonstrations:
    """Play the oracle on the curriculum's episodes until ``sequences`` of them succeeded.

    The oracle chooses among the ``train_grasps`` best grasps, the ones the policy is shown.
    """
    from vlgrasp_env.env import VLGraspClutterEnv

    env = make_native_env(config)
    native = env.unwrapped
    assert isinstance(native, VLGraspClutterEnv)
    features = ObservationEncoder(encoder)
    crop_shape = tuple(int(v) for v in env.observation_space["crops"].feature_space.shape)  # type: ignore[index]
    states: list[dict[str, np.ndarray]] = []
    actions: list[int] = []
    kept = episodes = successes = 0
    bar = tqdm(total=sequences, desc="oracle sequences", unit="seq", disable=not progress)
    try:
        while kept < sequences:
            stage = config.stage_of(episodes)
            oracle = _OracleEpisode(native, config, features, crop_shape)
            # an episode with nothing graspable even after the env's redraws ends at once
            played = rollout(
                env,
                oracle.act,
                seed=episode_seed(config, episodes),
                options={"stage": stage},
                on_step=oracle.saw,
            )
            episodes += 1
            successes += played.success
            if played.success:
                states += oracle.states
                actions += oracle.actions
                kept += 1
                bar.update(1)
    finally:
        bar.close()
        env.close()
    return Demonstrations(states, actions, kept, episodes, successes)


class _OracleEpisode:
    """The oracle's choices in one episode, with the state each was made in (encoded as the policy sees
    it) and the grasps that failed (the oracle does not try a failed pose again)."""

    def __init__(
        self, native: Any, config: TrainConfig, features: ObservationEncoder, crop_shape: Any
    ) -> None:
        self.native, self.config, self.features, self.crop_shape = native, config, features, crop_shape
        self.failed: list[tuple[np.ndarray, np.ndarray]] = []
        self.cleared = 0
        self.states: list[dict[str, np.ndarray]] = []
        self.actions: list[int] = []
        self.tried: tuple[np.ndarray, np.ndarray] | None = None

    def act(self, obs: dict[str, Any], _mask: np.ndarray) -> int:
        from vlgrasp_agents.baselines.oracle import oracle_action

        cfg, grasps = self.config, self.native.grasp_set
        action, rule = oracle_action(
            self.native, obs, self.failed, limit=cfg.train_grasps, cleared=self.cleared
        )
        self.cleared += rule == "clear"
        padded = pad_observation(obs, cfg.max_boxes, cfg.train_grasps, self.crop_shape)
        self.states.append(self.features.encode_batch([padded])[0])
        self.actions.append(action)
        self.tried = (grasps.positions[action].copy(), grasps.quaternions[action].copy())
        return int(action)

    def saw(self, step: Transition) -> None:
        if step.info.get("outcome") == "failed" and self.tried is not None:
            self.failed.append(self.tried)


def _batch(states: Sequence[dict[str, np.ndarray]]) -> dict[str, th.Tensor]:
    return {k: th.as_tensor(np.stack([s[k] for s in states])) for k in states[0]}


def _validate(agent: SACGraspAgent, config: TrainConfig, env: Any) -> tuple[float, float | None, int]:
    results = [
        run_episode(env, agent, seed, {"stage": 2}, case_name="validation", run=i)
        for i, seed in enumerate(validation_seeds(config))
    ]
    report = EvaluationReport(results)
    return report.success_rate, finite_or_none(report.motion_number), len(results)


def clone(
    run_dir: str | os.PathLike[str],
    config: TrainConfig | None = None,
    cloning: CloningConfig | None = None,
    encoder: VisionLanguageEncoder | None = None,
    progress: bool = True,
) -> Path:
    """Collect the oracle's sequences, fit the VLG policy to them, keep the best on validation."""
    start, load_start = time.perf_counter(), _load_average()
    config = config or load_config("default")
    if config.train_encoder:
        raise ConfigError(
            "behaviour cloning fits the policy to features of the frozen encoder; train_encoder is "
            "for reinforcement learning (vlgrasp train)"
        )
    cloning = cloning or CloningConfig()
    run = Path(run_dir)
    run.mkdir(parents=True, exist_ok=True)
    write_json_atomic(run / "config.json", {**config.to_dict(), "cloning": asdict(cloning)})
    encoder_given = encoder is not None
    if encoder is None:
        loaded = load_training_encoder(config)
        assert isinstance(loaded, VisionLanguageEncoder)  # train_encoder is refused above
        encoder = loaded
    th.manual_seed(cloning.seed)
    th.set_num_threads(config.torch_threads)
    rng = np.random.default_rng(cloning.seed)
    sequences = cloning.sequences or shipped_successes()
    demos = collect(config, sequences, encoder, progress)
    collect_s = time.perf_counter() - start
    write_json_atomic(run / "demonstrations.json", demos.summary())
    train_env = make_training_env(config, encoder)
    model = build_model(config, train_env)
    train_env.close()
    policy = model.policy
    parameters = [*policy.fusion.parameters(), *policy.actor.parameters()]
    optimizer = th.optim.Adam(parameters, lr=cloning.learning_rate)
    actions = th.as_tensor(demos.actions, dtype=th.long)
    metadata = {
        "config": config.to_dict(),
        "encoder_sha256": None if encoder_given else training_encoder_sha256(config),
        "trained_by": "behaviour cloning of the oracle",
    }
    validation_env = make_native_env(config)
    best: dict[str, Any] | None = None
    history: list[dict[str, float]] = []
    (run / "validation.csv").write_text(",".join(VALIDATION_COLUMNS) + "\n", encoding="utf-8")
    n = len(demos.states)
    for epoch in tqdm(range(1, cloning.epochs + 1), desc="cloning", unit="epoch", disable=not progress):
        policy.set_training_mode(True)
        order = rng.permutation(n)
        losses = []
        for i in range(0, n, cloning.batch_size):
            index = order[i : i + cloning.batch_size]
            batch = _batch([demos.states[j] for j in index])
            _, log_probs = policy.action_distribution(batch)
            loss = -log_probs.gather(1, actions[index, None]).mean()
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            losses.append(float(loss.detach()))
        history.append({"epoch": epoch, "loss": float(np.mean(losses))})
        if epoch % cloning.validate_every == 0 or epoch == cloning.epochs:
            policy.set_training_mode(False)
            agent = SACGraspAgent(policy, encoder, config.max_boxes, config.eval_grasps, metadata=metadata)
            success, motions, scenes = _validate(agent, config, validation_env)
            row = {
                "episode": epoch,
                "timesteps": n * epoch,
                "success_rate": round(success, 4),
                "motion_number": "" if motions is None else round(motions, 4),
                "scenes": scenes,
            }
            with (run / "validation.csv").open("a", newline="", encoding="utf-8") as handle:
                csv.DictWriter(handle, list(VALIDATION_COLUMNS), lineterminator="\n").writerow(row)
            key = (success, -(motions or 99.0))
            if best is None or key >= (best["success_rate"], -(best["motion_number"] or 99.0)):
                best = {"epoch": epoch, "success_rate": success, "motion_number": motions}
                agent.save(run / "best_policy.pt", epoch=epoch, validation=best)
    validation_env.close()
    policy.set_training_mode(False)
    SACGraspAgent(policy, encoder, config.max_boxes, config.eval_grasps, metadata=metadata).save(
        run / "final_policy.pt"
    )
    write_json_atomic(
        run / "summary.json",
        {
            "config": config.to_dict(),
            "cloning": asdict(cloning),
            "demonstrations": demos.summary(),
            "history": history,
            "best_validation": best,
            "collect_s": round(collect_s, 1),
            "wall_s": round(time.perf_counter() - start, 1),
            "load_average_start": load_start,
            "load_average_end": _load_average(),
            "cpu_count": os.cpu_count(),
            "encoder_sha256": metadata["encoder_sha256"],
            "env_fingerprint": env_fingerprint(config.robot),
            "env_robot": config.robot,
        },
    )
    return run


def main(argv: Sequence[str] | None = None) -> int:
    from vlgrasp_agents.common.dataclass_cli import add_dataclass_arguments, given_arguments

    parser = argparse.ArgumentParser(prog="python -m vlgrasp_agents.training.cloning", description=__doc__)
    parser.add_argument("--run-dir", type=Path, required=True, help="run folder to write")
    parser.add_argument("--config", default="default", help="training preset (network and curriculum)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    add_dataclass_arguments(parser, CloningConfig)
    args = parser.parse_args(argv)
    cloning = CloningConfig(**given_arguments(args, CloningConfig))
    for name in ("epochs", "batch_size", "validate_every"):
        if getattr(cloning, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(cloning, name)}")
    if cloning.sequences < 0:
        parser.error(f"--sequences must be >= 0 (0: match the shipped agent's run), got {cloning.sequences}")
    run = clone(args.run_dir, load_config(args.config), cloning, progress=not args.quiet)
    print(json.dumps(json.loads((run / "summary.json").read_text(encoding="utf-8"))["best_validation"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
