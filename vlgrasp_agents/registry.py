"""Policies by name: one registry for the CLI, evaluation and benchmarks, open to users' own policies.

A factory takes ``seed`` and keyword options (``checkpoint`` for learned agents) and returns a
:class:`~vlgrasp_agents.baselines.base.NativePolicy`. Built in:

- ``random``: a uniformly random valid grasp;
- ``clip-grounding``: the box most like the instruction (the grounding encoder), a random grasp of it;
- ``vlg``: the shipped trained VLG agent, or any trained policy file / ``DiscreteSAC`` zip via ``checkpoint``.

>>> register_policy("mine", lambda seed, **options: MyPolicy(seed))
>>> make_policy("mine", seed=0)

Users' policies reach ``vlgrasp evaluate`` two ways: a module that calls :func:`register_policy` when
imported (``--policy-module MODULE``; worker processes import it too), or an installed package's entry
point in the group ``vlgrasp.policies`` (``mine = "my_package.policies:make_mine"``), registered on first
lookup. docs/policies.md has a worked example.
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


def registered_factory(name: str) -> PolicyFactory:
    """The factory registered as ``name`` (entry points of installed packages included)."""
    _load_entry_points()
    if name not in _REGISTRY:
        raise UnknownPolicyError(
            f"unknown policy {name!r}; registered: {', '.join(policy_names())}. Register your own with "
            "register_policy in a module and pass it with --policy-module MODULE, or declare an entry "
            f"point in the group {ENTRY_POINT_GROUP!r}"
        )
    return _REGISTRY[name]


def policy_names() -> tuple[str, ...]:
    _load_entry_points()
    return tuple(sorted(_REGISTRY))


def make_policy(name: str, seed: int = 0, **options: Any) -> NativePolicy:
    """The policy registered as ``name``; options a factory does not take are an error naming them."""
    return registered_factory(name)(seed=seed, **options)


#: The entry-point group of installed packages' policies: ``name = "package.module:factory"``.
ENTRY_POINT_GROUP = "vlgrasp.policies"
_ENTRY_POINTS_LOADED = False


def _load_entry_points() -> None:
    """Register every ``vlgrasp.policies`` entry point once, by name; a factory's module is imported only
    when that policy is made (a broken plugin does not break the others)."""
    global _ENTRY_POINTS_LOADED
    if _ENTRY_POINTS_LOADED:
        return
    _ENTRY_POINTS_LOADED = True
    from importlib.metadata import entry_points

    for point in entry_points(group=ENTRY_POINT_GROUP):
        if point.name not in _REGISTRY:
            _REGISTRY[point.name] = _LazyFactory(point.name, point.value)


class _LazyFactory:
    """An entry point's factory, loaded on first call; a load error names the entry point."""

    def __init__(self, name: str, value: str) -> None:
        self.name, self.value = name, value
        self.__module__ = value.split(":", 1)[0]

    def __call__(self, **options: Any) -> NativePolicy:
        from importlib.metadata import EntryPoint

        try:
            factory = EntryPoint(self.name, self.value, ENTRY_POINT_GROUP).load()
        except (ImportError, AttributeError) as error:
            raise UnknownPolicyError(
                f"policy {self.name!r}: its entry point {self.value!r} ({ENTRY_POINT_GROUP}) cannot be "
                f"loaded: {error}"
            ) from error
        policy: NativePolicy = factory(**options)
        return policy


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
    acting: str | None = None,
) -> NativePolicy:
    """The shipped agent in its recorded acting mode, or a trained file in the mode its file records
    (greedy when it records none); ``acting`` names another mode (``ACTING_MODES``). ``encoder``: the
    embedded-encoder weights the file was trained beside, when they are not the default."""
    from vlgrasp_agents.sac.agent import ACTING_MODES, SACGraspAgent

    if acting is not None:
        if acting not in ACTING_MODES:
            raise ValueError(f"acting mode {acting!r} is not one of {', '.join(ACTING_MODES)}")
        if deterministic is not None or avoid_failed is not None:
            raise ValueError("pass acting= or deterministic= / avoid_failed=, not both")
        deterministic, avoid_failed = (ACTING_MODES[acting][k] for k in ("deterministic", "avoid_failed"))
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
        deterministic=deterministic,  # None: the mode the file records
        avoid_failed=avoid_failed,
        encoder_weights=encoder,
    )


register_policy("random", _random)
register_policy("clip-grounding", _clip_grounding)
register_policy("vlg", _vlg)
