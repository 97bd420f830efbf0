"""An encoder trained with the policy from random weights: the paper's "w/o pretraining" ablation.

Why it exists: Table I asks how much the encoder's pretraining buys. Here the same architecture as the
shipped encoder (the crop CNN and the text projection over frozen MiniLM sentence embeddings, see
:mod:`vlgrasp_agents.encoders.embedded`) starts from random weights and is trained by the policy's losses
only, with the fusion and the heads.

Two pieces, one per side of the replay buffer:

- :class:`PixelObservationEncoder` turns the padded env observation into what the buffer stores: the box
  crops resized to the tower's input (``"box_crops"``, (N_max, S, S, 3) uint8, zeros on padded boxes) and
  the frozen MiniLM embedding of the instruction (``"text_embedding"``, (T,)). Nothing learned is applied
  here, so stored states stay valid while the encoder trains. With ``grasp_poses=False`` it also drops
  the grasp poses (``"grasps"`` becomes (K_max, 1) zeros: SB3 cannot batch an empty axis) and the
  box-grasp map, for policies whose action index alone says where to grasp (CLIPORT-Grasp's grid,
  :mod:`vlgrasp_agents.cliport`): their thousands of poses would otherwise fill the buffer.
- :class:`InPolicyEncoderFusion` is a ``fusion_class`` for :class:`~vlgrasp_agents.sac.policies.
  DiscreteSACPolicy` (SB3's ``features_extractor_class`` hook): it encodes those crops and that embedding
  with its own :class:`~vlgrasp_agents.encoders.embedded.EmbeddedEncoder` (L2-normalised, as the frozen
  encoder's features are) and hands them to a :class:`~vlgrasp_agents.fusion.VLGFusion`. Its parameters are
  the fusion's, so the fusion optimiser trains them and the target fusion holds their Polyak copy.

Cost: every update encodes the crops of its batch three times (online and target fusion of the next state,
online fusion of the state, which keeps its gradients), which is what makes this row slower to train.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from numpy.typing import NDArray
from torch import nn

from vlgrasp_agents.encoders.base import crops_to_float
from vlgrasp_agents.encoders.embedded import EmbeddedEncoder, EmbeddedEncoderConfig, TextBackbone
from vlgrasp_agents.encoders.text_tower import MINILM_DIM
from vlgrasp_agents.fusion import FusionOutput, VLGFusion
from vlgrasp_env.wrappers import decode_instruction

#: Keys of the pixel layout that replace ``crops`` and ``instruction``.
PIXEL_KEYS = ("box_crops", "text_embedding")
#: ``encoder_sha256`` recorded in the policy files of runs whose encoder trained with the policy.
IN_POLICY_ENCODER = "trained-in-policy"


def pixel_space(
    space: spaces.Space[Any], image_size: int, text_dim: int = MINILM_DIM, grasp_poses: bool = True
) -> spaces.Dict:
    """The observation space after :class:`PixelObservationEncoder`; ValueError if ``space`` is not the
    padded layout."""
    from vlgrasp_agents.encoders.observation import check_padded_space

    check_padded_space(space)
    assert isinstance(space, spaces.Dict)
    n_max = space.spaces["crops"].shape[0]  # type: ignore[index]
    out: dict[str, spaces.Space[Any]] = {
        key: value for key, value in space.spaces.items() if key not in _dropped(grasp_poses)
    }
    out["box_crops"] = spaces.Box(0, 255, shape=(n_max, image_size, image_size, 3), dtype=np.uint8)
    out["text_embedding"] = spaces.Box(-1.0, 1.0, shape=(text_dim,), dtype=np.float32)
    if not grasp_poses:
        k_max = space.spaces["grasps"].shape[0]  # type: ignore[index]
        out["grasps"] = spaces.Box(-np.inf, np.inf, shape=(k_max, 1), dtype=np.float32)
    return spaces.Dict(out)


def holds_grasp_poses(space: spaces.Space[Any]) -> bool:
    """Whether a pixel-layout space keeps the grasp poses (False: the (K_max, 1) placeholder of
    ``grasp_poses=False``, whose action index alone says where to grasp)."""
    assert isinstance(space, spaces.Dict)
    return int(space["grasps"].shape[1]) > 1  # type: ignore[index]


def _dropped(grasp_poses: bool) -> tuple[str, ...]:
    """Keys of the padded layout that the pixel layout does not keep as they are."""
    return ("crops", "instruction") if grasp_poses else ("crops", "instruction", "grasps", "box_grasp_map")


class PixelObservationEncoder:
    """Padded observations -> resized crops and frozen instruction embeddings (no learned weights).

    :param text_backbone: the frozen sentence model (MiniLM, shared per process, by default).
    :param image_size: side the crops are resized to: the in-policy tower's input size.
    :param grasp_poses: keep the grasp poses and the box-grasp map (off: (K_max, 1) zeros, no map).
    """

    def __init__(
        self,
        text_backbone: TextBackbone | None = None,
        image_size: int = 32,
        text_dim: int = MINILM_DIM,
        cache_size: int = 4096,
        grasp_poses: bool = True,
    ) -> None:
        if image_size < 8:
            raise ValueError(f"image_size must be >= 8 pixels, got {image_size}")
        self._backbone = text_backbone
        self.image_size = int(image_size)
        self.grasp_poses = bool(grasp_poses)
        self.text_dim = int(text_dim)
        self.cache_size = cache_size
        self._cache: OrderedDict[str, NDArray[np.float32]] = OrderedDict()

    @property
    def text_backbone(self) -> TextBackbone:
        if self._backbone is None:
            from vlgrasp_agents.encoders.embedded import shared_text_tower

            self._backbone = shared_text_tower()
        return self._backbone

    def space(self, space: spaces.Space[Any]) -> spaces.Dict:
        return pixel_space(space, self.image_size, self.text_dim, self.grasp_poses)

    def text_embedding(self, instruction: str) -> NDArray[np.float32]:
        cached = self._cache.get(instruction)
        if cached is None:
            cached = np.asarray(self.text_backbone([instruction])[0], dtype=np.float32)
            if cached.shape != (self.text_dim,):
                raise ValueError(
                    f"the text backbone gave an embedding of shape {cached.shape}, "
                    f"expected ({self.text_dim},)"
                )
            cached.setflags(write=False)
            self._cache[instruction] = cached
            if len(self._cache) > self.cache_size:
                self._cache.popitem(last=False)
        else:
            self._cache.move_to_end(instruction)
        return cached

    def encode_batch(self, observations: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
        results: list[dict[str, Any]] = []
        for obs in observations:
            crops = np.asarray(obs["crops"])
            mask = obs.get("box_mask")
            index = np.flatnonzero(np.asarray(mask) > 0) if mask is not None else np.arange(crops.shape[0])
            box_crops = np.zeros((crops.shape[0], self.image_size, self.image_size, 3), np.uint8)
            if len(index):
                pixels = crops_to_float(np.ascontiguousarray(crops[index]), self.image_size)
                box_crops[index] = (
                    (pixels.permute(0, 2, 3, 1) * 255.0).round().clamp(0, 255).to(torch.uint8).numpy()
                )
            out = {key: value for key, value in obs.items() if key not in _dropped(self.grasp_poses)}
            if not self.grasp_poses:
                out["grasps"] = np.zeros((len(obs["grasps"]), 1), dtype=np.float32)
            out["box_crops"] = box_crops
            out["text_embedding"] = self.text_embedding(decode_instruction(obs["instruction"])).copy()
            results.append(out)
        return results


class InPolicyEncoderFusion(nn.Module):
    """:class:`~vlgrasp_agents.fusion.VLGFusion` behind an encoder of random weights that it trains.

    :param feature_dim: the length of ``text_embedding`` in the observation (the frozen text model's).
    :param encoder_config: the architecture of the encoder (``EmbeddedEncoderConfig.to_dict()``); the
        shipped encoder's by default, with ``text_in_dim`` set to ``feature_dim``.
    :param fusion_kwargs: everything else goes to ``VLGFusion`` (width, heads, layers, mode, ...).
    """

    #: the policy passes ``box_crops`` and ``text_embedding`` instead of encoder features
    reads_pixels = True

    def __init__(
        self,
        feature_dim: int,
        grasp_dim: int = 7,
        encoder_config: dict[str, Any] | None = None,
        **fusion_kwargs: Any,
    ) -> None:
        super().__init__()
        config = EmbeddedEncoderConfig.from_dict(
            {**EmbeddedEncoderConfig().to_dict(), **(encoder_config or {}), "text_in_dim": feature_dim}
        )
        self.encoder = EmbeddedEncoder(config, text_backbone=_no_text_backbone)
        self.fusion = VLGFusion(config.dim, grasp_dim=grasp_dim, **fusion_kwargs)
        self.width = self.fusion.width
        self.owner_attention = self.fusion.owner_attention

    def encode(
        self, box_crops: torch.Tensor, text_embedding: torch.Tensor, box_mask: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, N, S, S, 3) uint8 crops and (B, T) embeddings -> normalised (B, N, D) and (B, D) features,
        zero on padded boxes; only the real boxes go through the tower."""
        valid = box_mask.bool()
        batch, n_max = valid.shape
        dim = self.encoder.dim
        boxes = torch.zeros((batch, n_max, dim), dtype=torch.float32, device=box_crops.device)
        if bool(valid.any()):
            pixels = box_crops[valid].permute(0, 3, 1, 2).float().div(255.0)
            size = self.encoder.config.image.input_size
            if pixels.shape[-1] != size:
                pixels = nn.functional.interpolate(pixels, size=(size, size), mode="bilinear", antialias=True)
            features = nn.functional.normalize(self.encoder.image_features(pixels), dim=-1)
            boxes = boxes.index_put((valid,), features)
        text = nn.functional.normalize(
            self.encoder.text_features_from_embeddings(text_embedding.float()), dim=-1
        )
        return boxes, text

    def forward(
        self,
        box_crops: torch.Tensor,
        text_embedding: torch.Tensor,
        box_positions: torch.Tensor,
        box_mask: torch.Tensor,
        grasps: torch.Tensor,
        grasp_mask: torch.Tensor,
        need_weights: bool = False,
        box_grasp_map: torch.Tensor | None = None,
    ) -> FusionOutput:
        boxes, text = self.encode(box_crops, text_embedding, box_mask)
        return self.fusion(
            boxes,
            text,
            box_positions,
            box_mask,
            grasps,
            grasp_mask,
            need_weights=need_weights,
            box_grasp_map=box_grasp_map,
        )


def _no_text_backbone(texts: Sequence[str]) -> torch.Tensor:
    """The in-policy encoder reads stored embeddings; raw text never reaches it."""
    raise RuntimeError(
        "InPolicyEncoderFusion reads text embeddings from the observation, not strings; "
        "wrap the env with PixelObservationEncoder"
    )
