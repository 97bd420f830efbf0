"""VLG cross-attention fusion: per-grasp features from boxes, instruction and grasp poses.

Each grasp asks (query) which boxes it belongs to (keys: what the box looks like plus where it is) and reads
back how well those boxes match the instruction (values: box feature times text feature). The output is one
feature per grasp, so the heads on top work for any number of grasps K.

Modes (the paper's ablations):
- ``"vlg"``: values = f_v * f_l, keys = f_v + MLP(PE(centre)).
- ``"position_key"``: values as above, keys = the raw (normalised) 3D box centres.
- ``"film"``: values = gamma(f_l) * f_v + beta(f_l) (FiLM), keys as in ``"vlg"``.

``owner_attention`` (an option beyond the paper): each grasp attends only to the box the box-grasp map gives
it (the box of the object it lies on), and to every box when it has none. The paper's fusion must learn that
association from the grasp pose alone, which in the real env it had not done after 1,000 episodes (the
attention of the chosen grasp was mostly not on its own box); with the mask, a grasp's feature is its own
object's match to the instruction from the first update.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import torch as th
from torch import nn

from vlgrasp_agents.common.positional import NeRFPositionalEncoding
from vlgrasp_env.workspace import DEFAULT_WORKSPACE

FusionMode = Literal["vlg", "position_key", "film"]
FUSION_MODES: tuple[str, ...] = ("vlg", "position_key", "film")


class QuickGELU(nn.Module):
    """x * sigmoid(1.702 x), the activation of CLIP's text transformer."""

    def forward(self, x: th.Tensor) -> th.Tensor:
        return x * th.sigmoid(1.702 * x)


@dataclass
class FusionOutput:
    """Per-grasp features (B, K, width), zero on padded grasps; attention (B, K, N) of the last layer,
    averaged over heads, zero on padded boxes and grasps (None unless requested)."""

    features: th.Tensor
    attention: th.Tensor | None


class CrossAttentionBlock(nn.Module):
    """One pre-LN residual cross-attention block with a 4x QuickGELU MLP (CLIP text-transformer layout)."""

    def __init__(self, width: int, heads: int, key_dim: int, value_dim: int, mlp_ratio: int = 4) -> None:
        super().__init__()
        self.ln_q = nn.LayerNorm(width)
        self.ln_k = nn.LayerNorm(key_dim)
        self.ln_v = nn.LayerNorm(value_dim)
        self.attn = nn.MultiheadAttention(width, heads, kdim=key_dim, vdim=value_dim, batch_first=True)
        self.ln_2 = nn.LayerNorm(width)
        self.mlp = nn.Sequential(
            nn.Linear(width, width * mlp_ratio), QuickGELU(), nn.Linear(width * mlp_ratio, width)
        )

    def forward(
        self,
        x: th.Tensor,
        keys: th.Tensor,
        values: th.Tensor,
        key_padding: th.Tensor,
        need_weights: bool,
        attn_mask: th.Tensor | None = None,
    ) -> tuple[th.Tensor, th.Tensor | None]:
        out, weights = self.attn(
            self.ln_q(x),
            self.ln_k(keys),
            self.ln_v(values),
            key_padding_mask=None if attn_mask is not None else key_padding,
            need_weights=need_weights,
            attn_mask=attn_mask,
            average_attn_weights=True,
        )
        x = x + out
        x = x + self.mlp(self.ln_2(x))
        return x, weights


def _mlp(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class VLGFusion(nn.Module):
    """Cross-attention from grasps (queries) to boxes (keys/values).

    :param feature_dim: D, the dimension of box and text features (take it from the observation space).
    :param width: attention width; queries are projected to it.
    :param heads: attention heads (must divide ``width``).
    :param layers: number of stacked cross-attention blocks (all attend to the same keys and values).
    :param grasp_dim: length of the grasp vector (position + quaternion xyzw = 7).
    :param grasp_hidden: first hidden size of the query MLP (grasp_dim -> grasp_hidden -> width -> width).
    :param position_hidden: hidden size of the key position MLP (PE dims -> position_hidden -> D).
    :param multires: NeRF encoding frequencies (5 -> 3 + 30 = 33 dims).
    :param mode: ``"vlg"``, ``"position_key"`` or ``"film"`` (see the module docstring).
    :param query_position_encoding: also NeRF-encode the grasp position before the query MLP (an option
        beyond the paper: queries then see positions at the same frequencies as the keys).
    :param position_bounds: (3, 2) [min, max] per axis used to map box centres and grasp positions to
        [-1, 1] before encoding, so the encoding frequencies see the whole workspace; None keeps metres.
    :param owner_attention: each grasp attends only to its own box (see the module docstring); then
        ``forward`` needs the ``box_grasp_map``.
    """

    def __init__(
        self,
        feature_dim: int,
        width: int = 512,
        heads: int = 8,
        layers: int = 1,
        grasp_dim: int = 7,
        grasp_hidden: int = 256,
        position_hidden: int = 256,
        multires: int = 5,
        mode: FusionMode = "vlg",
        position_bounds: list[list[float]] | None = DEFAULT_WORKSPACE.bounds.tolist(),  # noqa: B008
        query_position_encoding: bool = False,
        owner_attention: bool = False,
    ) -> None:
        super().__init__()
        self.owner_attention = bool(owner_attention)
        if mode not in FUSION_MODES:
            raise ValueError(f"fusion mode {mode!r} is not one of {FUSION_MODES}")
        if width % heads != 0:
            raise ValueError(f"width {width} must be divisible by heads {heads}")
        if layers < 1:
            raise ValueError(f"layers must be >= 1, got {layers}")
        self.feature_dim = feature_dim
        self.width = width
        self.heads = heads
        self.mode: FusionMode = mode
        self.grasp_dim = grasp_dim
        if position_bounds is None:
            lo, hi = np.full(3, -1.0), np.full(3, 1.0)
        else:
            bounds = np.asarray(position_bounds, dtype=np.float64)
            if bounds.shape != (3, 2) or np.any(bounds[:, 1] <= bounds[:, 0]):
                raise ValueError(f"position_bounds must be (3, 2) [min, max] with max > min, got {bounds}")
            lo, hi = bounds[:, 0], bounds[:, 1]
        self.register_buffer("pos_centre", th.as_tensor((lo + hi) / 2, dtype=th.float32))
        self.register_buffer("pos_half", th.as_tensor((hi - lo) / 2, dtype=th.float32))

        self.query_position_encoding = query_position_encoding
        self.query_pe = NeRFPositionalEncoding(3, multires)
        query_in = grasp_dim - 3 + self.query_pe.output_dim if query_position_encoding else grasp_dim
        self.query_mlp = _mlp([query_in, grasp_hidden, width, width])
        key_dim = feature_dim
        if mode == "position_key":
            key_dim = 3
        else:
            self.pos_encoding = NeRFPositionalEncoding(3, multires)
            self.key_pos_mlp = _mlp([self.pos_encoding.output_dim, position_hidden, feature_dim])
        if mode == "film":
            self.film = nn.Linear(feature_dim, 2 * feature_dim)
        self.blocks = nn.ModuleList(
            CrossAttentionBlock(width, heads, key_dim, feature_dim) for _ in range(layers)
        )
        self.ln_final = nn.LayerNorm(width)

    def normalise_positions(self, xyz: th.Tensor) -> th.Tensor:
        centre: th.Tensor = self.pos_centre  # type: ignore[assignment]
        half: th.Tensor = self.pos_half  # type: ignore[assignment]
        return (xyz - centre) / half

    def forward(
        self,
        box_features: th.Tensor,
        text_feature: th.Tensor,
        box_positions: th.Tensor,
        box_mask: th.Tensor,
        grasps: th.Tensor,
        grasp_mask: th.Tensor,
        need_weights: bool = False,
        box_grasp_map: th.Tensor | None = None,
    ) -> FusionOutput:
        """Shapes: box_features (B,N,D), text_feature (B,D), box_positions (B,N,3), box_mask (B,N),
        grasps (B,K,7), grasp_mask (B,K), box_grasp_map (B,N,K) (read only with ``owner_attention``).
        Masks are 1/True for real entries."""
        if box_features.shape[-1] != self.feature_dim or text_feature.shape[-1] != self.feature_dim:
            raise ValueError(
                f"feature dim mismatch: fusion built for D={self.feature_dim}, got box_features "
                f"{tuple(box_features.shape)} and text_feature {tuple(text_feature.shape)}"
            )
        if grasps.shape[-1] != self.grasp_dim:
            raise ValueError(f"grasps must have last dim {self.grasp_dim}, got {tuple(grasps.shape)}")
        box_valid = box_mask.bool()
        grasp_valid = grasp_mask.bool()
        centres = self.normalise_positions(box_positions)
        text = text_feature.unsqueeze(1)

        if self.mode == "film":
            gamma, beta = self.film(text).chunk(2, dim=-1)
            values = gamma * box_features + beta
        else:
            values = box_features * text
        if self.mode == "position_key":
            keys = centres
        else:
            keys = box_features + self.key_pos_mlp(self.pos_encoding(centres))
        # Padded boxes must never be attended; a state with no box at all (only possible for padding rows)
        # would make the softmax NaN, so there we let it attend to everything and zero the result below.
        no_box = ~box_valid.any(dim=-1, keepdim=True)
        key_padding = ~box_valid & ~no_box

        grasp_pos = self.normalise_positions(grasps[..., :3])
        if self.query_position_encoding:
            grasp_pos = self.query_pe(grasp_pos)
        grasp_vec = th.cat([grasp_pos, grasps[..., 3:]], dim=-1)
        x = self.query_mlp(grasp_vec)
        attn_mask = self._owner_mask(box_grasp_map, key_padding) if self.owner_attention else None
        weights: th.Tensor | None = None
        for block in self.blocks:
            x, weights = block(x, keys, values, key_padding, need_weights, attn_mask)
        x = self.ln_final(x)
        keep = (grasp_valid & ~no_box).unsqueeze(-1)
        features = x * keep
        attention = None
        if need_weights and weights is not None:
            attention = weights * keep * box_valid.unsqueeze(1)
        return FusionOutput(features, attention)

    def _owner_mask(self, box_grasp_map: th.Tensor | None, key_padding: th.Tensor) -> th.Tensor:
        """(B * heads, K, N) bool, True where a grasp may not attend: every box but its own, or, for a
        grasp without a box, the padded boxes only."""
        if box_grasp_map is None:
            raise ValueError("owner_attention needs the box_grasp_map (B, N, K) in forward()")
        owned = box_grasp_map.transpose(1, 2) > 0.5  # (B, K, N)
        owned = owned & ~key_padding.unsqueeze(1)
        blocked = th.where(owned.any(dim=-1, keepdim=True), ~owned, key_padding.unsqueeze(1).expand_as(owned))
        return blocked.repeat_interleave(self.heads, dim=0)
