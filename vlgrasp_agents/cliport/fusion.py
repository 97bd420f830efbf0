"""CLIPORT-Grasp's network: a language-conditioned fully convolutional map over the top-down image.

Why it exists: the paper compares its grasp-level fusion with CLIPort, which scores every pixel and
rotation of a top-down image for the instruction and grasps at the best one. Here that is a
``fusion_class`` for :class:`~vlgrasp_agents.sac.policies.DiscreteSACPolicy`: it gives one feature per
action of :class:`~vlgrasp_agents.cliport.grid.TopDownGraspGrid` (cell x rotation, in the grid's order),
and the policy's per-grasp actor and critic heads turn them into logits and Q-values, so the same discrete
SAC learns it, with the same schedule as Ours.

The image is the env's whole top view (``crop_source="image"``), resized to one pixel per cell and stored
as pixels (:class:`~vlgrasp_agents.encoders.in_policy.PixelObservationEncoder`), so the network learns
from scratch as CLIPort's attention stream does. Its layout is a small U-Net: two stride-2 convolutions
down, the instruction's sentence embedding (frozen MiniLM, projected) multiplied into the bottleneck and
into each decoder level (CLIPort's language fusion is also a product of tiled text features with image
features), two upsamplings with skip connections back to one feature vector per rotation per pixel.
CLIPort's transport stream (placing) has no part in grasping and is left out.
"""

from __future__ import annotations

import torch
from torch import nn

from vlgrasp_agents.fusion import FusionOutput


def _conv(in_channels: int, out_channels: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(in_channels, out_channels, 3, stride=stride, padding=1), nn.ReLU())


class CLIPortFusion(nn.Module):
    """Per-action features (B, cells * cells * rotations, width) from the image and the instruction.

    :param feature_dim: length of ``text_embedding`` in the observation (the frozen text model's).
    :param grasp_dim: length of a stored grasp pose; the grid's poses carry nothing the index does not, so
        they are not stored (a placeholder column), and whatever is stored is ignored.
    :param cells: side of the image and of the action grid (the grid's ``cells``).
    :param rotations: rotations per cell (the grid's ``rotations``).
    :param width: feature length per action, read by the policy's heads.
    :param channels: channels of the first convolution; deeper levels have twice as many. Both sizes are
        small on purpose: an update runs the network on every state of the batch three times and the
        policy's heads on every one of the grid's actions (8,192 by default) of each.
    """

    #: the policy passes ``box_crops`` and ``text_embedding`` instead of encoder features
    reads_pixels = True
    #: no box-grasp map: every action belongs to the one whole-image box
    owner_attention = False

    def __init__(
        self,
        feature_dim: int,
        grasp_dim: int = 1,
        cells: int = 32,
        rotations: int = 8,
        width: int = 8,
        channels: int = 16,
    ) -> None:
        super().__init__()
        if cells % 4:
            raise ValueError(f"cells must be a multiple of 4 (two stride-2 levels), got {cells}")
        del grasp_dim
        self.cells, self.rotations, self.width = int(cells), int(rotations), int(width)
        c = int(channels)
        self.stem = _conv(3, c)
        self.down1 = _conv(c, 2 * c, stride=2)
        self.down2 = _conv(2 * c, 2 * c, stride=2)
        self.text = nn.ModuleList(nn.Linear(feature_dim, n) for n in (2 * c, 2 * c, c))
        self.up1 = _conv(4 * c, 2 * c)
        self.up2 = _conv(3 * c, c)
        self.head = nn.Conv2d(c, self.rotations * self.width, 1)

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
        """Box 0 is the whole image (``crop_source="image"``); the other arguments keep the fusion call."""
        del box_positions, box_mask, grasps, need_weights, box_grasp_map
        image = box_crops[:, 0].permute(0, 3, 1, 2).float().div(255.0)
        if image.shape[-1] != self.cells or image.shape[-2] != self.cells:
            raise ValueError(
                f"CLIPortFusion expects {self.cells} x {self.cells} images (one pixel per cell), got "
                f"{tuple(image.shape[-2:])}"
            )
        text = text_embedding.float()
        gates = [torch.tanh(layer(text))[:, :, None, None] for layer in self.text]
        skip0 = self.stem(image)
        skip1 = self.down1(skip0)
        x = self.down2(skip1) * gates[0]
        x = nn.functional.interpolate(x, scale_factor=2.0, mode="nearest")
        x = self.up1(torch.cat([x, skip1], dim=1)) * gates[1]
        x = nn.functional.interpolate(x, scale_factor=2.0, mode="nearest")
        x = self.up2(torch.cat([x, skip0], dim=1)) * gates[2]
        out = self.head(x)  # (B, R * W, H, W)
        batch = out.shape[0]
        features = out.view(batch, self.rotations, self.width, self.cells, self.cells)
        features = features.permute(0, 3, 4, 1, 2).reshape(batch, -1, self.width)
        if features.shape[1] != grasp_mask.shape[1]:
            raise ValueError(
                f"the observation has {grasp_mask.shape[1]} grasps, the grid {features.shape[1]} "
                f"({self.cells}^2 cells x {self.rotations} rotations): use the TopDownGraspGrid proposer"
            )
        return FusionOutput(features * grasp_mask[..., None].to(features.dtype), None)
