"""NeRF-style positional encoding of 3D points (the box centres that become attention keys)."""

from __future__ import annotations

import torch as th
from torch import nn


class NeRFPositionalEncoding(nn.Module):
    """Maps x (..., d) to [x, sin(2^k x), cos(2^k x) for k < multires] (..., d * (1 + 2 * multires)).

    Frequencies are powers of two as in NeRF, so that nearby centres stay distinguishable to an MLP that
    would otherwise see only a smooth function of three numbers. multires 5 on 3D gives 33 dims.
    """

    def __init__(self, input_dim: int = 3, multires: int = 5, include_input: bool = True) -> None:
        super().__init__()
        if multires < 0:
            raise ValueError(f"multires must be >= 0, got {multires}")
        self.input_dim = input_dim
        self.multires = multires
        self.include_input = include_input
        self.register_buffer("freqs", 2.0 ** th.arange(multires, dtype=th.float32), persistent=False)

    @property
    def output_dim(self) -> int:
        return self.input_dim * (int(self.include_input) + 2 * self.multires)

    def forward(self, x: th.Tensor) -> th.Tensor:
        if x.shape[-1] != self.input_dim:
            raise ValueError(f"expected last dim {self.input_dim}, got shape {tuple(x.shape)}")
        freqs: th.Tensor = self.freqs  # type: ignore[assignment]
        scaled = x.unsqueeze(-1) * freqs  # (..., d, multires)
        parts = [th.sin(scaled), th.cos(scaled)]
        enc = th.cat(parts, dim=-1).flatten(-2)  # (..., d * 2 * multires)
        return th.cat([x, enc], dim=-1) if self.include_input else enc
