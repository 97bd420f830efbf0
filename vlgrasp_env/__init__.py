"""vlgrasp_env: Gymnasium environments for language-conditioned grasping in clutter (PyBullet, CPU).

Importing this package registers every environment id in :data:`ENV_IDS` with Gymnasium. It never imports
torch, so the environment can be used with any learning framework.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from gymnasium.envs.registration import register, registry

try:
    __version__ = version("vlgrasp")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0+unknown"

_ENTRY_POINT = "vlgrasp_env.env:VLGraspClutterEnv"
#: id -> default keyword arguments. v0 is the curriculum env (stage chosen per reset, stage I by default);
#: Pile starts in stage II; UR5e swaps the floating gripper for the arm.
_VARIANTS: dict[str, dict[str, object]] = {
    "VLGraspClutter-v0": {},
    "VLGraspClutterPile-v0": {"stage": 2},
    "VLGraspClutterUR5e-v0": {"robot": "ur5e"},
}
for _env_id, _kwargs in _VARIANTS.items():
    if _env_id not in registry:
        register(id=_env_id, entry_point=_ENTRY_POINT, kwargs=_kwargs, disable_env_checker=False)

#: Every environment id this package registers.
ENV_IDS: tuple[str, ...] = tuple(_VARIANTS)

__all__ = ["ENV_IDS", "__version__"]
