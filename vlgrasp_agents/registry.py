"""Policies by name: one registry for the CLI, evaluation and benchmarks, open to users' own policies.

A factory takes ``seed`` and keyword options (``checkpoint`` for learned agents) and returns a
:class:`~vlgrasp_agents.baselines.base.NativePolicy`. Built in:

- ``random``: a uniformly random valid grasp;
- ``clip-grounding``: the box most like the instruction (the grounding encoder), a random grasp of it;
- ``vlg``: the shipped trained VLG agent, or any trained policy file / ``DiscreteSAC`` zip via ``checkpoint``.

>>> register_policy("mine", lambda seed, **options: MyPolicy(seed))
>>> make_policy("mine", seed=0)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from vlgrasp_agents.baselines.base import NativePolicy

PolicyFactory = Callable[..., NativePolicy]
_REGISTRY: dict[str, PolicyFactory] = {}


class UnknownPolicyError(KeyError):
    def __str__(self) -> str:
        return str(self.args[0])


def register_policy(name: str, factory: PolicyFactory, overwrite: bool = False) -> None:
    """Make ``make_policy(name, ...)`` call ``factory(seed=..., **options)``."""
    if not name or not isinstance(name, str):
        raise ValueError(f"a policy name must be a non-empty string, got {name!r}")
    if name in _REGISTRY and not overwrite:
        raise ValueError(f"a policy named {name!r} is already registered; pass overwrite=True to replace it")
    _REGISTRY[name] = factory


def policy_names() -> tuple[str, ...]:
    return tuple(sorted(_REGISTRY))


def make_policy(name: str, seed: int = 0, **options: Any) -> NativePolicy:
    """The policy registered as ``name``; options a factory does not take are an error naming them."""
    if name not in _REGISTRY:
        raise UnknownPolicyError(f"unknown policy {name!r}; registered: {', '.join(policy_names())}")
    return _REGISTRY[name](seed=seed, **options)


def _random(seed: int = 0) -> NativePolicy:
    from vlgrasp_agents.baselines import RandomPolicy

    return RandomPolicy(seed)


def _clip_grounding(seed: int = 0, encoder: str | None = None) -> NativePolicy:
    """The shipped grounding encoder, or other embedded-encoder weights (a checkpoint of ``pretrain``)."""
    from vlgrasp_agents.baselines import CLIPGroundingPolicy
    from vlgrasp_agents.encoders import EmbeddedEncoder, load_grounding_encoder

    return CLIPGroundingPolicy(
        load_grounding_encoder() if encoder is None else EmbeddedEncoder.load(encoder), seed
    )


def _vlg(
    seed: int = 0,
    checkpoint: str | None = None,
    max_grasps: int | None = None,
    deterministic: bool | None = None,
    avoid_failed: bool | None = None,
    encoder: str | None = None,
) -> NativePolicy:
    """The shipped agent in its recorded acting mode, or a trained file (greedy unless told otherwise);
    ``encoder``: the embedded-encoder weights the file was trained beside, when they are not the default."""
    from vlgrasp_agents.sac.agent import SACGraspAgent

    if checkpoint is None:
        if encoder is not None:
            raise ValueError("encoder= is for a trained file (checkpoint=); the shipped agent has its own")
        from vlgrasp_agents.agents import load_default_agent

        return load_default_agent(
            seed=seed, max_grasps=max_grasps, deterministic=deterministic, avoid_failed=avoid_failed
        )
    return SACGraspAgent.load(
        checkpoint,
        seed=seed,
        max_grasps=max_grasps,
        deterministic=True if deterministic is None else deterministic,
        avoid_failed=avoid_failed,
        encoder_weights=encoder,
    )


register_policy("random", _random)
register_policy("clip-grounding", _clip_grounding)
register_policy("vlg", _vlg)
