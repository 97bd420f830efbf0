"""The acting and validation processes of a training run, and the parent-side handle that talks to them.

Why child processes: on 2 CPU cores the env (PyBullet + the frozen encoder) and the SAC update each take
about half of a run; in one process they add up, in two they overlap. The learner (the main process) owns
the replay buffer and the update; the *actor* owns the env and a copy of the policy and plays episodes;
the *validator* owns a second env and plays the validation scenes of a weight snapshot, so validation
neither blocks the updates nor the acting.

Determinism does not depend on timing: the actor plays episode ``i`` with the weights the learner had after
processing every transition of the episodes before ``i - 1`` (a fixed lag of one episode; the learner sends
a snapshot at each episode boundary and the actor blocks until the one it needs has come), samples its
actions from a generator seeded from ``(seed, episode)`` and decides warm-up (random valid) actions from
its own timestep count. So the transitions, and so everything the learner does with them, are the same on
every run and after a resume.

Children are started with the ``spawn`` context (PyBullet and torch are not fork-safe once initialised), as
daemons (they die with a parent that exits normally); a parent killed outright closes its pipe ends, and a
child exits on the closed pipe. A child's exception is sent to the parent, which raises
:class:`WorkerError` with the child's traceback; every parent-side wait is bounded.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import queue
import threading
import time
import traceback
from collections.abc import Callable
from typing import Any

import numpy as np
import torch as th

from vlgrasp_agents.common.masks import sample_valid_indices
from vlgrasp_agents.common.processes import single_threaded_children, spawn_context
from vlgrasp_agents.encoders.base import VisionLanguageEncoder
from vlgrasp_agents.encoders.observation import ObservationTransform
from vlgrasp_agents.training.config import TrainConfig
from vlgrasp_env.rollout import Transition, rollout

#: a frozen encoder, or the transform of a training env (the in-policy encoder's crops)
AnyEncoder = VisionLanguageEncoder | ObservationTransform

#: Seconds the learner waits for one message from a child before it calls the child stuck.
WAIT_TIMEOUT_S = 900.0
#: Seconds a child waits for the learner before it assumes the learner is gone.
CHILD_TIMEOUT_S = 3600.0
#: Mixed into the actor's per-episode generator seed, so it never equals another generator of the run.
ACTOR_RNG_TAG = 0x5AC7

#: Policy weights as plain numpy arrays: the parts acting needs (the online fusion and the actor head).
Weights = dict[str, dict[str, np.ndarray]]
Connection = multiprocessing.connection.Connection


class WorkerError(RuntimeError):
    """A training child process failed, died or stopped answering; the message holds its traceback."""


def policy_weights(policy: Any) -> Weights:
    """A copy of the acting weights of a ``DiscreteSACPolicy`` (numpy: pickles without shared memory)."""
    return {
        part: {k: v.detach().cpu().numpy().copy() for k, v in getattr(policy, part).state_dict().items()}
        for part in ("fusion", "actor")
    }


def load_policy_weights(policy: Any, weights: Weights) -> None:
    for part, state in weights.items():
        getattr(policy, part).load_state_dict({k: th.from_numpy(np.array(v)) for k, v in state.items()})


def actor_rng(config: TrainConfig, episode: int) -> np.random.Generator:
    """The actor's generator for one episode: stateless, so a resumed run samples the same actions."""
    return np.random.default_rng([ACTOR_RNG_TAG, config.seed, episode])


class Worker:
    """Parent-side handle of one child process: start, send, bounded receive, close."""

    def __init__(self, name: str, target: Callable[..., None], *args: Any) -> None:
        context = spawn_context()
        self.name = name
        self.conn, child = context.Pipe(duplex=True)
        self.process = context.Process(
            target=_child_entry, args=(target, child, *args), name=f"vlgrasp-{name}", daemon=True
        )
        with single_threaded_children():
            self.process.start()
        child.close()  # only the child holds its end now: its death reads as EOF here

    def send(self, message: tuple[Any, ...]) -> None:
        try:
            self.conn.send(message)
        except (BrokenPipeError, ConnectionResetError, EOFError, OSError) as error:
            self._raise_dead(error)

    def poll(self) -> bool:
        """Whether a message is waiting (a dead child's EOF counts: the next ``recv`` raises)."""
        return bool(self.conn.poll(0))

    def recv(self, timeout: float = WAIT_TIMEOUT_S) -> tuple[Any, ...]:
        """The child's next message; :class:`WorkerError` on its error, death or silence past ``timeout``."""
        deadline = time.monotonic() + timeout
        while not self.conn.poll(min(1.0, max(0.0, deadline - time.monotonic()))):
            if not self.process.is_alive():
                self._raise_dead(None)
            if time.monotonic() >= deadline:
                raise WorkerError(
                    f"the training {self.name} process sent nothing for {timeout:.0f} s (stuck); stopping"
                )
        try:
            message: tuple[Any, ...] = self.conn.recv()
        except (EOFError, ConnectionResetError, OSError) as error:
            self._raise_dead(error)
        if message[0] == "error":
            self.close()
            raise WorkerError(f"the training {self.name} process failed:\n{message[1]}")
        return message

    def _raise_dead(self, error: BaseException | None) -> Any:
        self.process.join(timeout=5)
        raise WorkerError(
            f"the training {self.name} process died (exit code {self.process.exitcode}); a child that fails "
            "while starting prints its traceback on stderr (a script calling train() needs an "
            "`if __name__ == '__main__':` guard, the children are spawned)"
        ) from error

    def close(self) -> None:
        """Ask the child to stop, then make sure it has: join, terminate, kill."""
        if self.process.is_alive():
            try:
                self.conn.send(("stop",))
            except (BrokenPipeError, ConnectionResetError, EOFError, OSError):
                pass
            self.process.join(timeout=10)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join(timeout=5)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(timeout=5)
        self.conn.close()


class _Stop(Exception):
    """The learner asked the child to stop, or is gone."""


class Channel:
    """The child's end: a thread drains incoming messages into a queue, so the learner's sends never block
    on a child that is itself blocked sending (both pipe buffers full would deadlock)."""

    def __init__(self, conn: Connection) -> None:
        self.conn = conn
        self.inbox: queue.Queue[tuple[Any, ...] | None] = queue.Queue()
        threading.Thread(target=self._drain, name="inbox", daemon=True).start()

    def _drain(self) -> None:
        try:
            while True:
                message = self.conn.recv()
                self.inbox.put(message)
                if message[0] == "stop":
                    return
        except (EOFError, ConnectionResetError, OSError):
            self.inbox.put(None)  # the learner is gone

    def recv(self) -> tuple[Any, ...]:
        """The learner's next message; :class:`_Stop` on "stop", a closed pipe or long silence."""
        try:
            message = self.inbox.get(timeout=CHILD_TIMEOUT_S)
        except queue.Empty:
            raise _Stop from None
        if message is None or message[0] == "stop":
            raise _Stop
        return message

    def send(self, message: tuple[Any, ...]) -> None:
        try:
            self.conn.send(message)
        except (BrokenPipeError, ConnectionResetError, EOFError, OSError):
            raise _Stop from None


def _child_entry(target: Callable[..., None], conn: Connection, *args: Any) -> None:
    """Run ``target`` in the child; report any exception (with traceback) to the parent instead of hanging."""
    th.set_num_threads(1)
    channel = Channel(conn)
    try:
        target(channel, *args)
    except _Stop:
        pass
    except BaseException:  # the parent must hear of every failure
        try:
            conn.send(("error", traceback.format_exc()))
        except (BrokenPipeError, ConnectionResetError, EOFError, OSError):
            pass
        raise SystemExit(1) from None


def _child_model(config: TrainConfig, encoder: AnyEncoder | None) -> tuple[Any, Any]:
    """The child's training env and a policy-only model (a minimal replay buffer: it never learns)."""
    from vlgrasp_agents.training.setup import build_model, load_training_encoder, make_training_env

    if encoder is None:
        encoder = load_training_encoder(config)
    env = make_training_env(config, encoder)
    model = build_model(config.replace(buffer_size=config.batch_size), env)
    model.policy.set_training_mode(False)
    return env, model


def actor_main(
    channel: Channel,
    config: TrainConfig,
    encoder: AnyEncoder | None,
    start_episode: int,
    start_timesteps: int,
) -> None:
    """Play episodes ``start_episode ..`` with the weights the learner sends for each; send transitions.

    Messages in: ``("weights", episode, Weights)``, ``("stop",)``. Out: ``("ready",)``, then per episode
    ``("episode", episode, observations, actions, rewards, dones, info, timings)`` with ``observations``
    the encoded states s_0..s_n (the replay buffer's ``obs`` and ``next_obs`` are consecutive pairs).
    """
    from vlgrasp_agents.training.setup import episode_seed

    env, model = _child_model(config, encoder)
    policy = model.policy
    channel.send(("ready",))
    snapshots: dict[int, Weights] = {}
    loaded: int | None = None
    timesteps = start_timesteps
    send_wait_s = 0.0  # time the last send blocked on a busy learner: waiting too, counted with the next
    try:
        for episode in range(start_episode, config.total_episodes):
            t0 = time.perf_counter()
            while episode not in snapshots:
                message = channel.recv()
                if message[0] == "weights":
                    snapshots[int(message[1])] = message[2]
            wait_s = time.perf_counter() - t0 + send_wait_s
            if loaded != episode:
                load_policy_weights(policy, snapshots[episode])
                loaded = episode
            for old in [e for e in snapshots if e <= episode]:
                del snapshots[old]
            rng = actor_rng(config, episode)

            def act(obs: dict[str, np.ndarray], mask: np.ndarray, rng: np.random.Generator = rng) -> int:
                if timesteps < config.learning_starts:
                    return int(sample_valid_indices(obs["grasp_mask"][None], rng)[0])
                return _sample_policy(policy, obs, rng)

            def count(_step: Transition) -> None:
                nonlocal timesteps
                timesteps += 1

            # nothing graspable: an empty episode, logged as such
            played = rollout(
                env,
                act,
                seed=episode_seed(config, episode),
                options={"stage": config.stage_of(episode)},
                mask=lambda obs: obs["grasp_mask"],
                on_step=count,
                keep=True,
            )
            timings = {**played.timings, "actor_wait_s": wait_s}
            info, success = played.reset_info, played.success
            observations = [played.observation, *(t.next_observation for t in played.transitions)]
            actions = [t.action for t in played.transitions]
            rewards = [t.reward for t in played.transitions]
            dones = [t.done for t in played.transitions]
            row = {k: info[k] for k in ("instruction", "keyword", "keyword_type")}
            row["success"] = success
            t0 = time.perf_counter()
            channel.send(("episode", episode, observations, actions, rewards, dones, row, timings))
            send_wait_s = time.perf_counter() - t0
    finally:
        env.close()


def _sample_policy(policy: Any, obs: dict[str, np.ndarray], rng: np.random.Generator) -> int:
    """One action from the masked policy distribution, drawn with the episode's own generator."""
    with th.no_grad():
        tensor, _ = policy.obs_to_tensor(obs)
        probs, _ = policy.action_distribution(tensor)
    p = probs[0].double().cpu().numpy()
    total = p.sum()
    if total <= 0:
        return 0
    return int(rng.choice(p.size, p=p / total))


def validator_main(channel: Channel, config: TrainConfig, encoder: AnyEncoder | None) -> None:
    """Run the validation scenes for each weight snapshot sent; answer with success and motions.

    Messages in: ``("validate", episode, Weights)``, ``("stop",)``. Out: ``("ready",)``, then per request
    ``("validation", episode, success_rate, motion_number, scenes, seconds)``, in request order.
    """
    from vlgrasp_agents.evaluation import EvaluationReport, finite_or_none, run_episode
    from vlgrasp_agents.sac.agent import SACGraspAgent
    from vlgrasp_agents.training.setup import validation_seeds

    env, model = _child_model(config, encoder)
    native = env.env.env  # the native env under the padding and encoding wrappers
    agent = SACGraspAgent(
        model.policy, env.encoder, max_boxes=config.max_boxes, max_grasps=config.eval_grasps
    )
    channel.send(("ready",))
    try:
        while True:
            message = channel.recv()
            if message[0] != "validate":
                continue
            t0 = time.perf_counter()
            load_policy_weights(model.policy, message[2])
            results = [
                run_episode(native, agent, seed, {"stage": 2}, case_name="validation", run=i)
                for i, seed in enumerate(validation_seeds(config))
            ]
            report = EvaluationReport(results)
            channel.send(
                (
                    "validation",
                    int(message[1]),
                    float(report.success_rate),
                    finite_or_none(report.motion_number),
                    len(results),
                    time.perf_counter() - t0,
                ),
            )
    finally:
        env.close()
