"""vlgrasp_env: Gymnasium environments for language-conditioned grasping in clutter (PyBullet, CPU).

Importing this package registers every environment id in :data:`ENV_IDS` with Gymnasium. It never imports
torch, so the environment can be used with any learning framework.

``gym.make`` wraps each env in :class:`vlgrasp_env.wrappers.ResettableEnvChecker` (Gymnasium's passive
checker, fixed for resets that raise) instead of Gymnasium's own ``PassiveEnvChecker``. ``gym.make_vec``
with ``vectorization_mode="async"`` defaults to ``shared_memory=False``: the observation's variable-length
``Sequence`` spaces cannot live in shared memory.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version
from typing import Any

from gymnasium.envs.registration import VectorizeMode, WrapperSpec, register, registry

try:
    __version__ = version("vlgrasp")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0+unknown"

_ENTRY_POINT = "vlgrasp_env.env:VLGraspClutterEnv"
_CHECKER = WrapperSpec(
    name="ResettableEnvChecker", entry_point="vlgrasp_env.wrappers:ResettableEnvChecker", kwargs={}
)


class _SpecKwargs(dict[str, Any]):
    """Spec kwargs under which ``gym.make_vec(..., vectorization_mode="async")`` skips shared memory.

    ``AsyncVectorEnv`` defaults to ``shared_memory=True``, which cannot hold ``Sequence`` spaces. A spec
    cannot carry vector kwargs for one mode only (sync envs reject ``shared_memory``, and ``gym.make``
    would pass them to the env), so this mapping adds ``shared_memory=False`` to the vector kwargs that
    ``make_vec`` takes from it once it knows the mode is async; a ``shared_memory`` the caller passes wins.
    The order of the two pops does not matter: vector kwargs taken before the mode are a copy that the
    mode's pop completes in place (the caller's own dict is never changed). ``gym.make`` never pops, so for
    it these are the plain kwargs. An id registered elsewhere with the same entry point has plain kwargs
    (docs/gymnasium.md).
    """

    _mode: Any = None
    _vector_kwargs: dict[str, Any] | None = None

    def pop(self, key: str, *default: Any) -> Any:
        value = super().pop(key, *default)
        if key == "vectorization_mode":
            self._mode = value
            if _is_async(value) and self._vector_kwargs is not None:
                self._vector_kwargs.setdefault("shared_memory", False)
        elif key == "vector_kwargs":
            value = dict(value or {})
            if _is_async(self._mode):
                value.setdefault("shared_memory", False)
            self._vector_kwargs = value
        return value


def _is_async(mode: Any) -> bool:
    try:
        return VectorizeMode(mode) is VectorizeMode.ASYNC
    except ValueError:
        return False


#: id -> default keyword arguments. v0 is the curriculum env (stage chosen per reset, stage I by default);
#: Pile starts in stage II; UR5e swaps the floating gripper for the arm.
_VARIANTS: dict[str, dict[str, object]] = {
    "VLGraspClutter-v0": {},
    "VLGraspClutterPile-v0": {"stage": 2},
    "VLGraspClutterUR5e-v0": {"robot": "ur5e"},
}
for _env_id, _kwargs in _VARIANTS.items():
    if _env_id not in registry:
        register(
            id=_env_id,
            entry_point=_ENTRY_POINT,
            kwargs=_SpecKwargs(_kwargs),
            disable_env_checker=True,
            additional_wrappers=(_CHECKER,),
        )

#: Every environment id this package registers.
ENV_IDS: tuple[str, ...] = tuple(_VARIANTS)

__all__ = ["ENV_IDS", "__version__"]
