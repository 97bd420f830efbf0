"""Training checkpoints: everything needed to continue a run as if it had never stopped.

One file (``checkpoint.pt``) holds the networks, every optimizer, the entropy coefficient, the filled part
of the replay buffer, the RNG states (Python, numpy's global generator that SB3's buffer samples from, the
algorithm's warm-up generator, torch), the curriculum position and the counters. Environment RNG state is
not needed: every episode is reset with its own seed, derived from the run seed and the episode index.

It is written through :func:`vlgrasp_env.atomic.atomic_path` (temp file, fsync, rename), so a run killed
mid-save keeps its previous checkpoint; a damaged or foreign file is reported with its name (every member's
CRC is checked, and the pickle is read with ``weights_only=True``: :mod:`vlgrasp_agents.common.torch_files`).
"""

from __future__ import annotations

import os
import random
from pathlib import Path
from typing import Any

import numpy as np
import torch as th

from vlgrasp_agents.common.torch_files import load_torch_file
from vlgrasp_agents.sac.sac import DiscreteSAC
from vlgrasp_env.atomic import atomic_path

CHECKPOINT_FORMAT = "vlgrasp-train-checkpoint/1"


class CheckpointError(RuntimeError):
    """A training checkpoint is missing, damaged or does not fit the run; the message names the file."""


def _replay_state(model: DiscreteSAC) -> dict[str, Any]:
    buffer = model.replay_buffer
    assert buffer is not None
    size = buffer.buffer_size if buffer.full else buffer.pos
    state: dict[str, Any] = {"pos": buffer.pos, "full": buffer.full, "size": size}
    for name in ("observations", "next_observations"):
        state[name] = {k: np.ascontiguousarray(v[:size]) for k, v in getattr(buffer, name).items()}
    for name in ("actions", "rewards", "dones", "timeouts"):
        state[name] = np.ascontiguousarray(getattr(buffer, name)[:size])
    return state


def _restore_replay(model: DiscreteSAC, state: dict[str, Any]) -> None:
    buffer = model.replay_buffer
    assert buffer is not None
    size = int(state["size"])
    if size > buffer.buffer_size:
        raise CheckpointError(
            f"checkpoint replay holds {size} transitions, the buffer only {buffer.buffer_size}"
        )
    for name in ("observations", "next_observations"):
        target = getattr(buffer, name)
        for key, values in state[name].items():
            target[key][:size] = values
    for name in ("actions", "rewards", "dones", "timeouts"):
        getattr(buffer, name)[:size] = state[name]
    buffer.pos = int(state["pos"])
    buffer.full = bool(state["full"])


def save_checkpoint(path: str | os.PathLike[str], model: DiscreteSAC, progress: dict[str, Any]) -> Path:
    """Write the whole training state atomically; ``progress`` holds the trainer's counters."""
    optimizers = {f"opt{i}": opt.state_dict() for i, opt in enumerate(model.policy.optimizers)}
    payload: dict[str, Any] = {
        "format": CHECKPOINT_FORMAT,
        "progress": dict(progress),
        "policy": model.policy.state_dict(),
        "optimizers": optimizers,
        "log_ent_coef": None if model.log_ent_coef is None else model.log_ent_coef.detach().clone(),
        "ent_coef_optimizer": None
        if model.ent_coef_optimizer is None
        else model.ent_coef_optimizer.state_dict(),
        "counters": {
            "num_timesteps": model.num_timesteps,
            "n_updates": model._n_updates,
            "episode_num": model._episode_num,
        },
        "replay": _replay_state(model),
        "rng": {
            "python": random.getstate(),
            "numpy": np.random.get_state(),  # noqa: NPY002 (SB3's buffer samples from the global generator)
            "algorithm": model.np_random.bit_generator.state,
            "torch": th.get_rng_state(),
        },
    }
    with atomic_path(path, suffix=".pt") as temp:
        th.save(payload, temp)
    return Path(path)


def read_checkpoint(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The checkpoint's contents; :class:`CheckpointError` names the file when it is missing or damaged."""
    file = Path(path)
    if not file.is_file():
        raise CheckpointError(
            f"no checkpoint at {file}: the run has not written one yet (nothing to resume), or the file was "
            "removed; start a new run instead of --resume"
        )
    payload = load_torch_file(file, CheckpointError, "training checkpoint")
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{file} is not a {CHECKPOINT_FORMAT} training checkpoint")
    return payload


def restore_checkpoint(
    payload: dict[str, Any], model: DiscreteSAC, path: str | os.PathLike[str] = ""
) -> None:
    """Load networks, optimizers, entropy coefficient, replay, counters and RNG states into ``model``."""
    try:
        model.policy.load_state_dict(payload["policy"])
        for i, opt in enumerate(model.policy.optimizers):
            opt.load_state_dict(payload["optimizers"][f"opt{i}"])
    except (RuntimeError, KeyError, ValueError) as error:
        raise CheckpointError(f"checkpoint {path} does not fit this run's network: {error}") from error
    if payload["log_ent_coef"] is not None and model.log_ent_coef is not None:
        with th.no_grad():
            model.log_ent_coef.copy_(payload["log_ent_coef"])
        assert model.ent_coef_optimizer is not None
        model.ent_coef_optimizer.load_state_dict(payload["ent_coef_optimizer"])
    counters = payload["counters"]
    model.num_timesteps = int(counters["num_timesteps"])
    model._n_updates = int(counters["n_updates"])
    model._episode_num = int(counters["episode_num"])
    _restore_replay(model, payload["replay"])
    rng = payload["rng"]
    random.setstate(rng["python"])
    np.random.set_state(rng["numpy"])  # noqa: NPY002
    model.np_random.bit_generator.state = rng["algorithm"]
    th.set_rng_state(rng["torch"])
