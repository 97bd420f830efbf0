"""``FixedSizeObservation``: pads the variable-size native observation to fixed Box/MultiBinary spaces.

Stable-Baselines3 (and most RL code) needs fixed shapes; this wrapper gives the shared layout:
``crops`` (N_max, S, S, 3) uint8, ``box_positions`` (N_max, 3) float32, ``box_mask`` (N_max,),
``grasps`` (K_max, 7) float32, ``grasp_mask`` (K_max,), ``box_grasp_map`` (N_max, K_max) and
``instruction`` (128,) uint8 = the UTF-8 bytes of the text, zero padded. Padding is zeros; masks are 1
for real entries. Boxes beyond ``max_boxes`` and grasps beyond ``max_grasps`` are cut (grasps come best
first, so the cut keeps the best). The action is an index into the first ``max_grasps`` grasps.

Also here: :class:`PaddedActionAsFailure` (padded indices become failed attempts, for algorithms without
action masks such as DQN) and :class:`ResettableEnvChecker` (the env checker ``gym.make`` applies).
"""

from __future__ import annotations

import copy
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec
from gymnasium.wrappers import PassiveEnvChecker
from numpy.typing import NDArray

from vlgrasp_env.actions import action_index
from vlgrasp_env.env import GraspIndexSpace, VLGraspClutterEnv
from vlgrasp_env.task import FAILURE_REWARD

INSTRUCTION_BYTES = 128


def action_masks(env: gym.Env[Any, Any]) -> NDArray[np.bool_]:
    """The valid-grasp mask of ``env`` through any wrappers (sb3-contrib's convention), typed.

    ``env.unwrapped.action_masks()`` reads the base env's mask, which is not the padded one of a
    ``FixedSizeObservation``, and does not type-check (``Env`` has no ``action_masks``); this asks the
    outermost wrapper that has one. ``ActionMasker(env, lambda e: action_masks(e))`` works for MaskablePPO.
    """
    try:
        method = env.get_wrapper_attr("action_masks")
    except AttributeError:
        raise TypeError(
            f"{env} has no action_masks(): it is not a vlgrasp env (or a wrapper of one)"
        ) from None
    masks = np.asarray(method(), dtype=bool)
    return masks


def encode_instruction(text: str, length: int = INSTRUCTION_BYTES) -> NDArray[np.uint8]:
    """UTF-8 bytes of ``text``, cut to ``length`` (never inside a character) and zero padded."""
    data = text.encode("utf-8")[:length]
    while data:
        try:
            data.decode("utf-8")
            break
        except UnicodeDecodeError:
            data = data[:-1]
    out = np.zeros(length, dtype=np.uint8)
    out[: len(data)] = np.frombuffer(data, dtype=np.uint8)
    return out


def decode_instruction(values: NDArray[np.integer] | str) -> str:
    """Inverse of :func:`encode_instruction` (trailing zeros dropped); a str passes through unchanged.

    The one decoder of the padded layout: the agents package reads instructions back through it too.
    """
    if isinstance(values, str):
        return values
    array = np.asarray(values)
    if array.ndim != 1:
        raise ValueError(f"instruction bytes must be 1-D, got shape {array.shape}")
    raw = array.astype(np.uint8).tobytes().rstrip(b"\x00")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ValueError(f"instruction bytes are not valid UTF-8: {raw!r}") from error


def pad_observation(
    obs: dict[str, Any], max_boxes: int, max_grasps: int, crop_shape: tuple[int, ...]
) -> dict[str, Any]:
    """The fixed-size layout of one native observation (see the module docstring); stateless, so agents
    that act on native observations pad with it too."""
    n_max, k_max = max_boxes, max_grasps
    crops = np.asarray(obs["crops"], dtype=np.uint8).reshape(-1, *crop_shape)
    grasps = np.asarray(obs["grasps"], dtype=np.float32).reshape(-1, 7)
    n, k = min(len(crops), n_max), min(len(grasps), k_max)
    bgm = np.asarray(obs["box_grasp_map"], dtype=np.int8).reshape(len(crops), len(grasps))
    out: dict[str, Any] = {
        "crops": np.zeros((n_max, *crop_shape), dtype=np.uint8),
        "box_positions": np.zeros((n_max, 3), dtype=np.float32),
        "box_mask": np.zeros(n_max, dtype=np.int8),
        "grasps": np.zeros((k_max, 7), dtype=np.float32),
        "grasp_mask": np.zeros(k_max, dtype=np.int8),
        "box_grasp_map": np.zeros((n_max, k_max), dtype=np.int8),
        "instruction": encode_instruction(str(obs["instruction"])),
    }
    out["crops"][:n] = crops[:n]
    out["box_positions"][:n] = np.asarray(obs["box_positions"], dtype=np.float32).reshape(-1, 3)[:n]
    out["box_mask"][:n] = 1
    out["grasps"][:k] = grasps[:k]
    out["grasp_mask"][:k] = 1
    out["box_grasp_map"][:n, :k] = bgm[:n, :k]
    return out


class FixedSizeObservation(gym.Wrapper[dict[str, Any], np.int64, dict[str, Any], Any]):
    """Pad/cut boxes to ``max_boxes`` and grasps to ``max_grasps``, with masks (see the module docstring)."""

    def __init__(self, env: gym.Env[Any, Any], max_boxes: int = 20, max_grasps: int = 100) -> None:
        super().__init__(env)
        if max_boxes < 1 or max_grasps < 1:
            raise ValueError(f"max_boxes and max_grasps must be >= 1, got {max_boxes}, {max_grasps}")
        crop_space = env.observation_space["crops"].feature_space  # type: ignore[index]
        self.crop_shape = tuple(int(v) for v in crop_space.shape)
        self.max_boxes = int(max_boxes)
        self.max_grasps = int(max_grasps)
        n, k = self.max_boxes, self.max_grasps
        self.observation_space = spaces.Dict(
            {
                "crops": spaces.Box(0, 255, (n, *self.crop_shape), np.uint8),
                "box_positions": spaces.Box(-np.inf, np.inf, (n, 3), np.float32),
                "box_mask": spaces.MultiBinary(n),
                "grasps": spaces.Box(-np.inf, np.inf, (k, 7), np.float32),
                "grasp_mask": spaces.MultiBinary(k),
                "box_grasp_map": spaces.MultiBinary([n, k]),
                "instruction": spaces.Box(0, 255, (INSTRUCTION_BYTES,), np.uint8),
            }
        )
        self._index_space = GraspIndexSpace(k)
        self.action_space = self._index_space
        self._valid = 0

    def pad(self, obs: dict[str, Any]) -> dict[str, Any]:
        """The fixed-size form of one native observation."""
        out = pad_observation(obs, self.max_boxes, self.max_grasps, self.crop_shape)
        k = int(out["grasp_mask"].sum())
        self._valid = k
        self._index_space.valid_count = k
        return out

    def action_masks(self) -> NDArray[np.bool_]:
        """(max_grasps,) bool, True for real grasps (sb3-contrib's MaskablePPO reads this)."""
        if isinstance(self.unwrapped, VLGraspClutterEnv):
            self.unwrapped._require_open("action_masks()")
        mask = np.zeros(self.max_grasps, dtype=bool)
        mask[: self._valid] = True
        return mask

    def _info(self, info: dict[str, Any]) -> dict[str, Any]:
        info = dict(info)
        info["action_mask"] = self.action_masks()
        return info

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        return self.pad(obs), self._info(info)

    def step(self, action: Any) -> tuple[dict[str, Any], SupportsFloat, bool, bool, dict[str, Any]]:
        index = action_index(action)
        if index is not None:
            if self._valid <= index < self.max_grasps:
                raise ValueError(
                    f"action {index} is a padded index (masked out by action_masks()); valid actions are "
                    f"the integers 0..{self._valid - 1}"
                )
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self.pad(obs), reward, terminated, truncated, self._info(info)


class PaddedActionAsFailure(gym.Wrapper[Any, Any, Any, Any]):
    """A padded grasp index becomes a failed attempt instead of an error (for algorithms without masks).

    DQN and other unmasked algorithms pick any index of ``Discrete(K_max)``, padded ones included (the
    native env and :class:`FixedSizeObservation` raise on those). Here such a step gets the failure reward
    (-1), counts as a grasp, leaves the scene (and so the observation) unchanged, and truncates the episode
    when the grasp budget is used up, so a policy learns to avoid padding. ``info["padded_action"]`` is True
    for such steps. Wrap outermost (e.g. around an encoded :class:`FixedSizeObservation`): the observation
    returned is the last one this wrapper passed on. Indices outside ``Discrete(n)`` still raise.
    """

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        super().__init__(env)
        if not isinstance(env.unwrapped, VLGraspClutterEnv):
            raise TypeError(f"PaddedActionAsFailure wraps a VLGraspClutterEnv, got {type(env.unwrapped)}")
        if not isinstance(env.action_space, spaces.Discrete):
            raise TypeError(f"PaddedActionAsFailure needs a Discrete action space, got {env.action_space}")
        self._last: tuple[Any, dict[str, Any]] | None = None

    def action_masks(self) -> NDArray[np.bool_]:
        """The mask of the wrapped env (a masked algorithm can still use it)."""
        masks: NDArray[np.bool_] = self.env.get_wrapper_attr("action_masks")()
        return masks

    def _padded(self, action: Any) -> bool:
        index = action_index(action)
        n = int(self.env.action_space.n)  # type: ignore[attr-defined]
        return index is not None and 0 <= index < n and not bool(self.action_masks()[index])

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        self._last = None
        obs, info = self.env.reset(seed=seed, options=options)
        self._last = (obs, info)
        return obs, {**info, "padded_action": False}

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        if not self._padded(action):
            obs, reward, terminated, truncated, info = self.env.step(action)
            self._last = (obs, info)
            return obs, reward, terminated, truncated, {**info, "padded_action": False}
        native: VLGraspClutterEnv = self.env.unwrapped  # type: ignore[assignment]
        truncated, native_info = native.record_failed_attempt()
        assert self._last is not None  # an open episode means a reset passed through this wrapper
        obs, last_info = self._last
        counts = ("is_success", "grasped", "num_grasps", "outcome", "physics_steps", "settle_steps")
        info = {**last_info, **{key: native_info[key] for key in counts}, "padded_action": True}
        self._last = (obs, info)
        return copy.deepcopy(obs), FAILURE_REWARD, False, truncated, info


class ResettableEnvChecker(PassiveEnvChecker[Any, Any]):
    """Gymnasium's ``PassiveEnvChecker``, except that a first reset or step that raises is checked again.

    ``PassiveEnvChecker`` (Gymnasium 1.x) marks its first reset as checked before running it: when that
    reset raises (a bad option), it keeps no reset data and every later step raises ``TypeError`` after
    the grasp ran. ``gym.make`` applies this checker to the vlgrasp ids instead (see ``vlgrasp_env``).
    """

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        first = not self.checked_reset
        try:
            return super().reset(seed=seed, options=options)
        except BaseException:
            if first:
                self.checked_reset = False
            raise

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        first = not self.checked_step
        try:
            return super().step(action)
        except BaseException:
            if first:
                self.checked_step = False
            raise

    @property
    def spec(self) -> EnvSpec | None:  # type: ignore[override]
        """The spec with this wrapper listed, so ``gym.make(env.spec)`` rebuilds the same stack."""
        return gym.Wrapper.spec.fget(self)  # type: ignore[attr-defined]
