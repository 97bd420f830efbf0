"""``train(config) -> run folder``: the VLG agent trained by discrete SAC on the real env, resumable.

Why an episode loop of our own rather than ``DiscreteSAC.learn``: the curriculum changes the env's stage per
episode, every episode is reset with its own seed (so a resumed run replays exactly the episodes a fresh run
would), and a checkpoint must hold the replay buffer, RNG states and curriculum position. The algorithm's
pieces are SB3's: its replay buffer, its ``train()`` update, its logger (tensorboard).

Speed on 2 CPU cores (``python -m benchmarks.train_speed``): the encoder is frozen, so states enter the
buffer as features (no crops, no re-encoding at update time); training states carry the best
``train_grasps`` proposals as queries; one torch thread per process; and, with ``actor_process`` (the
default), acting and learning overlap: a child process (:mod:`vlgrasp_agents.training.actor`) owns the env,
the frozen encoder and a policy copy and plays episodes, while this process adds their transitions to the
buffer and runs the updates on the usual schedule; a second child runs the validation scenes. The actor
plays episode ``i`` with the weights as they were after the episodes before ``i - 1`` (a fixed lag of one
episode, never a timing-dependent one) and samples from a generator seeded by ``(seed, episode)``, so a
run is deterministic and a resume (whose checkpoint holds that stale snapshot) continues it exactly.
``actor_process=False`` keeps the single-process loop, where acting and learning alternate.

A run folder holds ``config.json``, ``episodes.csv`` (one row per episode), ``validation.csv``, ``tb/``
(tensorboard), ``checkpoint.pt`` (every ``checkpoint_every`` episodes, at the stage change and at the end),
``best_policy.pt`` (the policy that scored best on the validation scenes: random stage-II scenes whose seeds
no training episode uses, never the test arrangements), ``final_policy.pt`` and ``summary.json``.

Size: the episode loop, checkpointing and resumption share one :class:`Trainer`'s state; keeping them
together is what lets a resumed run replay exactly what a fresh run would.
"""

from __future__ import annotations

import copy
import csv
import io
import os
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.logger import configure
from tqdm.auto import tqdm

from vlgrasp_agents.common.masks import sample_valid_indices
from vlgrasp_agents.common.reproducible import kernel_settings
from vlgrasp_agents.encoders.base import VisionLanguageEncoder
from vlgrasp_agents.encoders.observation import ObservationTransform
from vlgrasp_agents.evaluation import EvaluationReport, finite_or_none, run_episode
from vlgrasp_agents.sac.agent import SACGraspAgent
from vlgrasp_agents.training.actor import (
    Weights,
    Worker,
    actor_main,
    policy_weights,
    validator_main,
)
from vlgrasp_agents.training.checkpoint import (
    CheckpointError,
    read_checkpoint,
    restore_checkpoint,
    save_checkpoint,
)
from vlgrasp_agents.training.config import (
    FIELDS_ADDED_LATER,
    TrainConfig,
    load_config,
    read_config_file,
)
from vlgrasp_agents.training.logs import EPISODE_COLUMNS, VALIDATION_COLUMNS, RunLogError, read_log
from vlgrasp_agents.training.run_lock import run_folder_lock
from vlgrasp_agents.training.setup import (
    build_model,
    episode_seed,
    load_training_encoder,
    make_native_env,
    make_training_env,
    training_encoder_sha256,
    validation_seeds,
)
from vlgrasp_env.atomic import atomic_path, write_json_atomic
from vlgrasp_env.fingerprint import env_fingerprint
from vlgrasp_env.rollout import Transition, rollout


@dataclass
class StepTimings:
    """Wall seconds spent per part of training, summed (the speed benchmark reads them).

    With the actor process, ``reset_s``, ``act_s`` and ``env_step_s`` are the actor's (sent with each
    episode), ``validation_s`` the validator's, the rest the learner's; the ``*_wait_s`` fields say how long
    each side idled for the other, which is what is left of the overlap.
    """

    reset_s: float = 0.0
    act_s: float = 0.0
    env_step_s: float = 0.0
    update_s: float = 0.0
    validation_s: float = 0.0
    checkpoint_s: float = 0.0
    steps: int = 0
    resets: int = 0
    updates: int = 0
    #: learner waiting for the actor's next episode (and for the children to start)
    learner_wait_s: float = 0.0
    #: actor waiting for the weight snapshot of its next episode (or for the learner to take an episode)
    actor_wait_s: float = 0.0
    #: learner waiting for validation results it cannot go on without (before the final checkpoint)
    validation_wait_s: float = 0.0

    def as_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


def _load_average() -> float | None:
    try:
        return float(os.getloadavg()[0])
    except OSError:
        return None


def _span(episodes: list[int]) -> str:
    shown = ", ".join(str(e) for e in episodes[:5])
    return shown + (f" and {len(episodes) - 5} more" if len(episodes) > 5 else "")


class Trainer:
    """One run: builds env and model, runs the curriculum, logs, validates and checkpoints."""

    def __init__(
        self,
        config: TrainConfig,
        run_dir: str | os.PathLike[str],
        encoder: VisionLanguageEncoder | ObservationTransform | None = None,
        progress: bool = True,
        on_episode: Callable[[int], None] | None = None,
    ) -> None:
        self.config = config
        self.run_dir = Path(run_dir)
        # children load the config's encoder themselves; a given one travels to them (pickled)
        self._encoder_given = encoder is not None
        self.encoder = encoder if encoder is not None else load_training_encoder(config)
        self.progress = progress
        self.on_episode = on_episode
        self.timings = StepTimings()
        self.episode = 0
        self.elapsed_before = 0.0
        self.best: dict[str, Any] | None = None
        self._validation_env: gym.Env[Any, Any] | None = None
        # actor-process mode: the children, the snapshot the actor plays episode ``self.episode`` with and
        # the one it plays the next with, and validations sent but not answered yet (oldest first)
        self._actor: Worker | None = None
        self._validator: Worker | None = None
        self._actor_weights: Weights | None = None
        self._next_actor_weights: Weights | None = None
        self._pending: list[dict[str, Any]] = []
        self._scratch_policy: Any = None

    @property
    def checkpoint_path(self) -> Path:
        return self.run_dir / "checkpoint.pt"

    # -- set-up ---------------------------------------------------------------------------------------
    def _start(self, resume: bool) -> None:
        th.set_num_threads(self.config.torch_threads)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.env = make_training_env(self.config, self.encoder)
        self.model = build_model(self.config, self.env)
        self.model.set_logger(configure(str(self.run_dir / "tb"), ["tensorboard"]))
        self.model._current_progress_remaining = 1.0
        if resume:
            payload = read_checkpoint(self.checkpoint_path)
            restore_checkpoint(payload, self.model, self.checkpoint_path)
            progress = payload["progress"]
            self.episode = int(progress["episode"])
            self.elapsed_before = float(progress.get("elapsed_s", 0.0))
            self.best = progress.get("best")
            self.timings = StepTimings(
                **{
                    k: v
                    for k, v in progress.get("timings", {}).items()
                    if k in StepTimings.__dataclass_fields__
                }
            )
            self._actor_weights = progress.get("actor_weights")
            self._pending = list(progress.get("pending_validations", []))
            self._truncate_log("episodes.csv", EPISODE_COLUMNS, self.episode, expected=range(self.episode))
            # validations answered by the checkpoint (those of its own episode included) stay; pending
            # ones are run again
            pending = {int(p["episode"]) for p in self._pending}
            cfg = self.config
            answered = [
                e
                for e in range(1, self.episode + 1)
                if cfg.validation_every
                and (e % cfg.validation_every == 0 or e == cfg.total_episodes)
                and e not in pending
            ]
            self._truncate_log(
                "validation.csv",
                VALIDATION_COLUMNS,
                self.episode + 1,
                lambda row: int(row["episode"]) not in pending,
                expected=answered,
            )
        else:
            write_json_atomic(self.run_dir / "config.json", self.config.to_dict())
            for name, columns in (("episodes.csv", EPISODE_COLUMNS), ("validation.csv", VALIDATION_COLUMNS)):
                with atomic_path(self.run_dir / name) as temp:
                    temp.write_text(",".join(columns) + "\n", encoding="utf-8")

    def _truncate_log(
        self,
        name: str,
        columns: tuple[str, ...],
        episode: int,
        keep: Callable[[dict[str, str]], bool] | None = None,
        expected: Iterable[int] = (),
    ) -> None:
        """Drop rows written after the checkpoint: the resumed run writes them again, identically.

        The rows the checkpoint has seen written (``expected``, by episode) must all be there, whole and
        once each: a log that lost rows cannot be rebuilt, so resume refuses it rather than go on with a
        history that no longer matches the weights."""
        try:
            log = read_log(self.run_dir / name, columns)
        except RunLogError as error:
            raise CheckpointError(str(error)) from None
        # a row cut short by the kill is dropped: if the checkpoint had seen it written, it is missed below
        rows = [row for row in log.rows if int(row["episode"]) < episode and (keep is None or keep(row))]
        logged = [int(row["episode"]) for row in rows]
        wanted = list(expected)
        if logged != wanted:
            lost = sorted(set(wanted) - set(logged))
            twice = sorted({e for e in logged if logged.count(e) > 1})
            what = f"lacks the rows of episodes {_span(lost)}" if lost else f"repeats episodes {_span(twice)}"
            raise CheckpointError(
                f"{self.run_dir / name} {what}, which the checkpoint (episode {self.episode}) has written: "
                "the log was cut or edited and the run cannot be resumed with a complete history; restore "
                "the file or start a new run"
            )
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=list(columns), lineterminator="\n", extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
        with atomic_path(self.run_dir / name) as temp:
            temp.write_text(buffer.getvalue(), encoding="utf-8")

    # -- the loop -------------------------------------------------------------------------------------
    def run(self, resume: bool = False) -> Path:
        self._start(resume)
        cfg = self.config
        start = time.perf_counter()
        load_start = _load_average()
        recent: deque[tuple[bool, int, float]] = deque(maxlen=50)
        bar = tqdm(
            total=cfg.total_episodes,
            initial=self.episode,
            desc="train",
            unit="ep",
            disable=not self.progress,
            dynamic_ncols=True,
        )
        episodes_csv = (self.run_dir / "episodes.csv").open("a", newline="", encoding="utf-8")
        writer = csv.DictWriter(episodes_csv, fieldnames=list(EPISODE_COLUMNS), lineterminator="\n")
        try:
            if cfg.actor_process:
                self._start_children()
            while self.episode < cfg.total_episodes:
                if cfg.actor_process:
                    row = self._learn_episode()
                else:
                    row = self._run_episode(self.episode)
                self.episode += 1
                self.model._episode_num = self.episode
                if cfg.actor_process:
                    self._send_snapshot()  # first: the actor may be waiting for it
                writer.writerow(row)
                episodes_csv.flush()
                recent.append((bool(row["success"]), int(row["grasps"]), float(row["reward"])))
                self._log_episode(row)
                bar.update(1)
                successes = [s for s, _, _ in recent]
                motions = [g for s, g, _ in recent if s]
                bar.set_postfix(
                    stage=row["stage"],
                    success=f"{np.mean(successes):.2f}",
                    motions=f"{np.mean(motions):.2f}" if motions else "-",
                    alpha=f"{float(self.model._ent_coef_value()):.3f}",
                )
                if cfg.validation_every and (
                    self.episode % cfg.validation_every == 0 or self.episode == cfg.total_episodes
                ):
                    if cfg.actor_process:
                        self._submit_validation()
                    else:
                        self._validate(start)
                if cfg.actor_process:
                    # answered validations are recorded as they come; the last ones are waited for
                    self._collect_validations(wait=self.episode == cfg.total_episodes)
                # every checkpoint_every episodes, at the stage change (a place to restart stage II from)
                # and at the end; never twice for one episode
                if self.episode in (cfg.stage1_episodes, cfg.total_episodes) or (
                    self.episode % cfg.checkpoint_every == 0
                ):
                    self._checkpoint(start)
                if self.on_episode is not None:
                    self.on_episode(self.episode)
            if cfg.actor_process:
                self._collect_validations(wait=True)  # a resume of a finished run's pending ones
        finally:
            episodes_csv.close()
            bar.close()
            self._close_children()
        self._finish(start, load_start)
        return self.run_dir

    # -- actor-process mode ---------------------------------------------------------------------------
    def _start_children(self) -> None:
        """Start actor and validator; send the actor its first two snapshots and resend pending validations.

        The actor plays episode ``i`` with the weights after episodes ``< i - 1``: on a fresh run the
        initial ones for episodes 0 and 1; on resume the checkpoint's stale snapshot for ``self.episode``
        and the current weights for the one after.
        """
        cfg = self.config
        encoder = self.encoder if self._encoder_given else None
        if self.episode < cfg.total_episodes:
            self._actor = Worker("actor", actor_main, cfg, encoder, self.episode, self.model.num_timesteps)
        if cfg.validation_every and (self._pending or self.episode < cfg.total_episodes):
            self._validator = Worker("validator", validator_main, cfg, encoder)
        current = policy_weights(self.model.policy)
        self._actor_weights = self._actor_weights if self._actor_weights is not None else current
        self._next_actor_weights = current
        t0 = time.perf_counter()
        for worker in (self._actor, self._validator):
            if worker is not None:
                worker.recv()  # "ready": set-up errors surface here, before any episode
        self.timings.learner_wait_s += time.perf_counter() - t0
        if self._actor is not None:
            self._actor.send(("weights", self.episode, self._actor_weights))
            if self.episode + 1 < cfg.total_episodes:
                self._actor.send(("weights", self.episode + 1, current))
        for entry in self._pending:
            self._send_validation(entry)

    def _close_children(self) -> None:
        for worker in (self._actor, self._validator):
            if worker is not None:
                worker.close()
        self._actor = self._validator = None

    def _learn_episode(self) -> dict[str, Any]:
        """Take the actor's next episode: add its transitions and run the updates on today's schedule."""
        cfg = self.config
        model = self.model
        assert self._actor is not None
        t0 = time.perf_counter()
        message = self._actor.recv()
        self.timings.learner_wait_s += time.perf_counter() - t0
        _, episode, observations, actions, rewards, dones, info, timings = message
        if episode != self.episode:
            raise RuntimeError(f"the actor sent episode {episode}, the learner expected {self.episode}")
        for key in ("reset_s", "act_s", "env_step_s", "actor_wait_s"):
            setattr(self.timings, key, getattr(self.timings, key) + float(timings[key]))
        self.timings.resets += 1
        self.timings.steps += len(actions)
        for j, action in enumerate(actions):
            # the grasp budget is part of the task, so every episode end is terminal (no bootstrapping)
            model.replay_buffer.add(  # type: ignore[union-attr]
                {k: v[None] for k, v in observations[j].items()},  # type: ignore[arg-type]
                {k: v[None] for k, v in observations[j + 1].items()},  # type: ignore[arg-type]
                np.array([action]),
                np.array([rewards[j]], dtype=np.float32),
                np.array([dones[j]]),
                [{}],
            )
            model.num_timesteps += 1
            self._update_on_schedule()
        return {
            "episode": episode,
            "stage": cfg.stage_of(episode),
            "seed": episode_seed(cfg, episode),
            "instruction": info["instruction"],
            "keyword": info["keyword"],
            "keyword_type": info["keyword_type"],
            "grasps": len(actions),
            "reward": round(float(sum(rewards)), 6),
            "success": int(info["success"]),
            "timesteps": model.num_timesteps,
        }

    def _update_on_schedule(self) -> None:
        """The SAC update after a new transition: after ``learning_starts``, every ``train_freq`` steps."""
        cfg, model = self.config, self.model
        if model.num_timesteps >= cfg.learning_starts and model.num_timesteps % cfg.train_freq == 0:
            t0 = time.perf_counter()
            model.train(cfg.gradient_steps, cfg.batch_size)
            self.timings.update_s += time.perf_counter() - t0
            self.timings.updates += cfg.gradient_steps

    def _send_snapshot(self) -> None:
        """At the boundary before episode ``e``: the current weights are those for episode ``e + 1``."""
        current = policy_weights(self.model.policy)
        self._actor_weights, self._next_actor_weights = self._next_actor_weights, current
        if self._actor is not None and self.episode + 1 < self.config.total_episodes:
            self._actor.send(("weights", self.episode + 1, current))

    def _submit_validation(self) -> None:
        """Hand the current weights to the validator; the answer is recorded when it comes."""
        state = {k: v.detach().clone() for k, v in self.model.policy.state_dict().items()}
        entry = {"episode": self.episode, "timesteps": self.model.num_timesteps, "state": state}
        self._pending.append(entry)
        self._send_validation(entry)

    def _send_validation(self, entry: dict[str, Any]) -> None:
        assert self._validator is not None
        weights = {
            part: {
                k[len(part) + 1 :]: v.numpy().copy()
                for k, v in entry["state"].items()
                if k.startswith(part + ".")
            }
            for part in ("fusion", "actor")
        }
        self._validator.send(("validate", int(entry["episode"]), weights))

    def _collect_validations(self, wait: bool) -> None:
        """Record the answered validations in request order (so best-policy selection is deterministic)."""
        t0 = time.perf_counter()
        while self._pending and self._validator is not None and (wait or self._validator.poll()):
            _, episode, success, motion_number, scenes, seconds = self._validator.recv()
            entry = self._pending.pop(0)
            if episode != entry["episode"]:
                raise RuntimeError(f"validation of episode {episode} answered, {entry['episode']} expected")
            self.timings.validation_s += float(seconds)
            if self._scratch_policy is None:
                self._scratch_policy = copy.deepcopy(self.model.policy)
            self._scratch_policy.load_state_dict(entry["state"])
            self._record_validation(
                episode,
                int(entry["timesteps"]),
                success,
                motion_number,
                scenes,
                self._agent_of(self._scratch_policy),
            )
        if wait:
            self.timings.validation_wait_s += time.perf_counter() - t0

    def _run_episode(self, episode: int) -> dict[str, Any]:
        cfg = self.config
        model = self.model
        stage = cfg.stage_of(episode)
        seed = episode_seed(cfg, episode)

        def act(obs: dict[str, np.ndarray], mask: np.ndarray) -> int:
            if model.num_timesteps < cfg.learning_starts:
                return int(sample_valid_indices(obs["grasp_mask"][None], model.np_random)[0])
            return int(np.asarray(model.predict(obs, deterministic=False)[0]).reshape(()))

        def learn(step: Transition) -> None:
            # the grasp budget is part of the task, so every episode end is terminal (no bootstrapping)
            model.replay_buffer.add(  # type: ignore[union-attr]
                {k: v[None] for k, v in step.observation.items()},  # type: ignore[arg-type]
                {k: v[None] for k, v in step.next_observation.items()},  # type: ignore[arg-type]
                np.array([step.action]),
                np.array([step.reward], dtype=np.float32),
                np.array([step.done]),
                [{}],
            )
            model.num_timesteps += 1
            self._update_on_schedule()

        # an episode with nothing graspable even after the env's redraws ends at once, logged as such
        grasp_mask = lambda obs: obs["grasp_mask"]  # noqa: E731
        played = rollout(self.env, act, seed=seed, options={"stage": stage}, mask=grasp_mask, on_step=learn)
        for key in ("reset_s", "act_s", "env_step_s"):
            setattr(self.timings, key, getattr(self.timings, key) + played.timings[key])
        self.timings.resets += 1
        self.timings.steps += played.steps
        info = played.reset_info
        instruction, keyword, keyword_type = info["instruction"], info["keyword"], info["keyword_type"]
        grasps, total_reward, success = played.steps, played.total_reward, played.success
        return {
            "episode": episode,
            "stage": stage,
            "seed": seed,
            "instruction": instruction,
            "keyword": keyword,
            "keyword_type": keyword_type,
            "grasps": grasps,
            "reward": round(total_reward, 6),
            "success": int(success),
            "timesteps": model.num_timesteps,
        }

    def _log_episode(self, row: dict[str, Any]) -> None:
        logger = self.model.logger
        logger.record("episode/reward", row["reward"])
        logger.record("episode/success", row["success"])
        logger.record("episode/grasps", row["grasps"])
        logger.record("episode/stage", row["stage"])
        logger.dump(step=self.model.num_timesteps)

    # -- validation, checkpoints, end -----------------------------------------------------------------
    def agent(self, max_grasps: int | None = None) -> SACGraspAgent:
        """The current policy as a native-observation agent (greedy)."""
        return self._agent_of(self.model.policy, max_grasps)

    def _agent_of(self, policy: Any, max_grasps: int | None = None) -> SACGraspAgent:
        return SACGraspAgent(
            policy,
            self.encoder,
            max_boxes=self.config.max_boxes,
            max_grasps=max_grasps or self.config.eval_grasps,
            metadata={
                "config": self.config.to_dict(),
                "encoder_sha256": None if self._encoder_given else training_encoder_sha256(self.config),
                "acting_mode": "greedy",  # how validation chose it; vlgrasp evaluate acts so by default
            },
        )

    def _validate(self, start: float) -> None:
        """Single-process validation: the learner plays the validation scenes itself."""
        t0 = time.perf_counter()
        if self._validation_env is None:
            self._validation_env = make_native_env(self.config)
        agent = self.agent()
        results = [
            run_episode(self._validation_env, agent, seed, {"stage": 2}, case_name="validation", run=i)
            for i, seed in enumerate(validation_seeds(self.config))
        ]
        self.model.policy.set_training_mode(True)
        report = EvaluationReport(results)
        motion_number = finite_or_none(report.motion_number)
        self._record_validation(
            self.episode, self.model.num_timesteps, report.success_rate, motion_number, len(results), agent
        )
        self.timings.validation_s += time.perf_counter() - t0

    def _record_validation(
        self,
        episode: int,
        timesteps: int,
        success: float,
        motion_number: float | None,
        scenes: int,
        agent: SACGraspAgent,
    ) -> None:
        """Log one validation and keep ``agent`` as ``best_policy.pt`` if it is the best so far."""
        row = {
            "episode": episode,
            "timesteps": timesteps,
            "success_rate": round(success, 4),
            "motion_number": "" if motion_number is None else round(motion_number, 4),
            "scenes": scenes,
        }
        with (self.run_dir / "validation.csv").open("a", newline="", encoding="utf-8") as handle:
            csv.DictWriter(handle, fieldnames=list(VALIDATION_COLUMNS), lineterminator="\n").writerow(row)
        self.model.logger.record("validation/success_rate", success)
        if motion_number is not None:
            self.model.logger.record("validation/motion_number", motion_number)
        self.model.logger.dump(step=timesteps)
        # best = highest success, then fewest motions; later episodes win ties (more training)
        key = (success, -(motion_number or 99.0))
        if self.best is None or key >= (self.best["success_rate"], -(self.best["motion_number"] or 99.0)):
            self.best = {"episode": episode, "success_rate": success, "motion_number": motion_number}
            agent.save(self.run_dir / "best_policy.pt", episode=episode, validation=self.best)

    def _progress(self, start: float) -> dict[str, Any]:
        return {
            "episode": self.episode,
            "stage": self.config.stage_of(self.episode),
            "elapsed_s": self.elapsed_before + time.perf_counter() - start,
            "best": self.best,
            "timings": self.timings.as_dict(),
            "config": self.config.to_dict(),
            # actor-process mode: what the actor needs to play the next episode as if never stopped (the
            # one-episode-stale weights), and validations sent but not answered (run again on resume)
            "actor_weights": self._actor_weights,
            "pending_validations": list(self._pending),
        }

    def _checkpoint(self, start: float) -> None:
        t0 = time.perf_counter()
        save_checkpoint(self.checkpoint_path, self.model, self._progress(start))
        self.timings.checkpoint_s += time.perf_counter() - t0

    def _finish(self, start: float, load_start: float | None) -> None:
        self.agent().save(self.run_dir / "final_policy.pt", episode=self.episode)
        summary = {
            "config": self.config.to_dict(),
            "episodes": self.episode,
            "timesteps": self.model.num_timesteps,
            "wall_s": round(self.elapsed_before + time.perf_counter() - start, 2),
            "timings": self.timings.as_dict(),
            "best_validation": self.best,
            "load_average_start": load_start,
            "load_average_end": _load_average(),
            "cpu_count": os.cpu_count(),
            "torch_threads": th.get_num_threads(),
            **kernel_settings(),  # another capability or MKL path trains other weights from the same seed
            # the policy is only valid beside the encoder it was trained with
            "encoder_sha256": None if self._encoder_given else training_encoder_sha256(self.config),
            # ... and it learnt the grasps and physics of this env version
            "env_fingerprint": env_fingerprint(self.config.robot),
            "env_robot": self.config.robot,
        }
        write_json_atomic(self.run_dir / "summary.json", summary)
        if self._validation_env is not None:
            self._validation_env.close()
        self.env.close()


def train(
    config: TrainConfig | str | None = None,
    run_dir: str | os.PathLike[str] | None = None,
    resume: bool = False,
    encoder: VisionLanguageEncoder | ObservationTransform | None = None,
    progress: bool = True,
) -> Path:
    """Train (or, with ``resume``, continue) a run; returns its folder.

    ``config``: a :class:`TrainConfig`, a preset name or a config file (None: the default preset). On
    resume the run's own ``config.json`` is used, and ``config`` must be None or equal to it.
    """
    if resume and run_dir is None:
        raise ValueError("resume needs the run folder")
    if not resume and not isinstance(config, TrainConfig):
        config = load_config(config)
    if run_dir is None:
        assert isinstance(config, TrainConfig)
        run_dir = Path("runs") / f"{config.method}-seed{config.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
    if resume and not (Path(run_dir) / "config.json").is_file():
        raise CheckpointError(f"{run_dir} has no config.json: it is not a training run folder")
    with run_folder_lock(run_dir):  # one process per folder, held until the run has written everything
        return _train_locked(config, Path(run_dir), resume, encoder, progress)


def _train_locked(
    config: TrainConfig | str | None,
    run_dir: Path,
    resume: bool,
    encoder: VisionLanguageEncoder | ObservationTransform | None,
    progress: bool,
) -> Path:
    if resume:
        stored = load_config(None, **{**FIELDS_ADDED_LATER, **read_config_file(run_dir / "config.json")})
        if isinstance(config, TrainConfig) and config != stored:
            raise ValueError(
                f"the config differs from the one {run_dir} was started with; resume uses its own"
            )
        config = stored
    assert isinstance(config, TrainConfig)
    if not resume and (run_dir / "checkpoint.pt").exists():
        raise FileExistsError(f"{run_dir} already holds a run; use --resume {run_dir} or another folder")
    return Trainer(config, run_dir, encoder=encoder, progress=progress).run(resume=resume)
