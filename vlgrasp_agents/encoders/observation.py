"""Turning the padded env observation into encoder features, for one env or a vector of envs.

The policy reads features, not pixels or text: ``"crops"`` becomes ``"box_features"`` (N_max, D) and
``"instruction"`` becomes ``"text_feature"`` (D,); positions, grasps, the box-grasp map and the masks pass
through unchanged. Padded boxes (``box_mask == 0``) are not encoded; their feature rows are zeros, like
every other padding in the layout. Features are the encoder's normalised ones (see ``encoders.base``).
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping, Sequence
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from numpy.typing import NDArray

from vlgrasp_agents.encoders.base import VisionLanguageEncoder
from vlgrasp_env.wrappers import decode_instruction

ENCODED_KEYS = ("box_features", "text_feature")
_REPLACED = ("crops", "instruction")


def check_padded_space(space: spaces.Space[Any]) -> None:
    """ValueError naming the problem unless ``space`` is the ``FixedSizeObservation`` layout."""
    if not isinstance(space, spaces.Dict):
        raise ValueError(f"EncodeObservation needs a Dict observation space, got {type(space).__name__}")
    missing = [key for key in _REPLACED if key not in space.spaces]
    if missing:
        raise ValueError(
            f"observation space lacks {', '.join(missing)}; wrap the env in FixedSizeObservation first"
        )
    crops = space.spaces["crops"]
    if not isinstance(crops, spaces.Box) or len(crops.shape) != 4 or crops.shape[-1] != 3:
        raise ValueError(
            f"'crops' must be a Box of shape (N_max, S, S, 3) (the FixedSizeObservation layout), got {crops}"
        )
    instruction = space.spaces["instruction"]
    if not isinstance(instruction, spaces.Box) or len(instruction.shape) != 1:
        raise ValueError(
            "'instruction' must be a 1-D uint8 Box of UTF-8 bytes (the FixedSizeObservation layout), "
            f"got {instruction}"
        )


def encoded_space(space: spaces.Space[Any], dim: int) -> spaces.Dict:
    """The observation space after encoding; raises ValueError if ``space`` is not the padded layout."""
    check_padded_space(space)
    assert isinstance(space, spaces.Dict)
    crops = space.spaces["crops"]
    assert crops.shape is not None
    n_max = crops.shape[0]
    out: dict[str, spaces.Space[Any]] = {
        key: value for key, value in space.spaces.items() if key not in _REPLACED
    }
    out["box_features"] = spaces.Box(-1.0, 1.0, shape=(n_max, dim), dtype=np.float32)
    out["text_feature"] = spaces.Box(-1.0, 1.0, shape=(dim,), dtype=np.float32)
    return spaces.Dict(out)


class ObservationEncoder:
    """Encodes padded observations with one encoder; caches one text feature per instruction string."""

    def __init__(self, encoder: VisionLanguageEncoder, cache_size: int = 4096) -> None:
        if not isinstance(encoder, VisionLanguageEncoder):
            raise TypeError(f"{type(encoder).__name__} does not implement VisionLanguageEncoder")
        self.encoder = encoder
        if isinstance(encoder, torch.nn.Module):
            encoder.eval()
        self.cache_size = cache_size
        self._text_cache: OrderedDict[str, NDArray[np.float32]] = OrderedDict()

    @property
    def dim(self) -> int:
        return int(self.encoder.dim)

    def space(self, space: spaces.Space[Any]) -> spaces.Dict:
        """The encoded form of the padded ``space``."""
        return encoded_space(space, self.dim)

    def text_feature(self, instruction: str) -> NDArray[np.float32]:
        """Cached (D,) feature of one instruction."""
        cached = self._text_cache.get(instruction)
        if cached is not None:
            self._text_cache.move_to_end(instruction)
            return cached
        with torch.no_grad():
            feature = self.encoder.encode_text([instruction])[0].cpu().numpy().astype(np.float32)
        feature = np.clip(feature, -1.0, 1.0)
        feature.setflags(write=False)
        self._text_cache[instruction] = feature
        if len(self._text_cache) > self.cache_size:
            self._text_cache.popitem(last=False)
        return feature

    def encode_batch(self, observations: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
        """Encode several padded observations, all their real crops in one image batch."""
        selected: list[NDArray[np.uint8]] = []
        rows: list[NDArray[np.intp]] = []
        for obs in observations:
            crops = np.asarray(obs["crops"])
            mask = obs.get("box_mask")
            index = np.flatnonzero(np.asarray(mask) > 0) if mask is not None else np.arange(crops.shape[0])
            rows.append(index)
            selected.append(crops[index])
        all_crops = np.concatenate(selected) if selected else np.zeros((0, 1, 1, 3), np.uint8)
        with torch.no_grad():
            features = self.encoder.encode_images(all_crops).cpu().numpy().astype(np.float32)
        features = np.clip(features, -1.0, 1.0)
        results: list[dict[str, Any]] = []
        start = 0
        for obs, index in zip(observations, rows, strict=True):
            n_max = np.asarray(obs["crops"]).shape[0]
            box_features = np.zeros((n_max, self.dim), dtype=np.float32)
            box_features[index] = features[start : start + len(index)]
            start += len(index)
            out = {key: value for key, value in obs.items() if key not in _REPLACED}
            out["box_features"] = box_features
            out["text_feature"] = self.text_feature(decode_instruction(obs["instruction"])).copy()
            results.append(out)
        return results


class ObservationTransform(Protocol):
    """What turns padded observations into the policy's input: :class:`ObservationEncoder` (frozen
    encoder features) or :class:`~vlgrasp_agents.encoders.in_policy.PixelObservationEncoder` (crops and
    text embeddings for an encoder that trains with the policy)."""

    def space(self, space: spaces.Space[Any]) -> spaces.Dict: ...

    def encode_batch(self, observations: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]: ...


def as_transform(
    encoder: VisionLanguageEncoder | ObservationTransform, cache_size: int = 4096
) -> ObservationTransform:
    """A transform as it is, an encoder wrapped in :class:`ObservationEncoder`."""
    if isinstance(encoder, VisionLanguageEncoder):
        return ObservationEncoder(encoder, cache_size=cache_size)
    if callable(getattr(encoder, "encode_batch", None)) and callable(getattr(encoder, "space", None)):
        return encoder
    raise TypeError(
        f"{type(encoder).__name__} is neither a VisionLanguageEncoder nor an observation transform "
        "(encode_batch and space)"
    )


class EncodeObservation(gym.ObservationWrapper):
    """Replaces crops and instruction of a ``FixedSizeObservation`` env by encoder features (or, given a
    :class:`~vlgrasp_agents.encoders.in_policy.PixelObservationEncoder`, by what an encoder trained with
    the policy reads).

    >>> env = EncodeObservation(FixedSizeObservation(gym.make("VLGraspClutter-v0")), load_default_encoder())
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        encoder: VisionLanguageEncoder | ObservationTransform,
        cache_size: int = 4096,
    ) -> None:
        super().__init__(env)
        self.encoder = as_transform(encoder, cache_size=cache_size)
        self.observation_space = self.encoder.space(env.observation_space)

    def observation(self, observation: Mapping[str, Any]) -> dict[str, Any]:
        return self.encoder.encode_batch([observation])[0]

    def action_masks(self) -> NDArray[np.bool_]:
        """The wrapped env's mask (encoding leaves the grasps as they are), so ``ActionMasker(env,
        lambda e: e.action_masks())`` works on an encoded env as on the others."""
        from vlgrasp_env.wrappers import action_masks

        return action_masks(self.env)
