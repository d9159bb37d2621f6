"""Augmentation of whole batches of faces for training (:mod:`emonav.face.train`): flip, rotation,
scale, shift, contrast and brightness, and random crops at the same pixel scale."""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F

__all__ = ["augment"]


def augment(x: torch.Tensor, gen: torch.Generator, size: int | None = None) -> torch.Tensor:
    """A random variant of each face: flip, rotation ±10°, scale ×0.9–1.1, shift ±8 %,
    contrast ×0.8–1.2, brightness ±0.15, and with `size` < the input side a random size×size
    crop at the same pixel scale. x: (N, 1, S, S) in [−1, 1]; result (N, 1, size, size)."""
    n, side = x.shape[0], x.shape[-1]
    out = side if size is None else size
    if not 1 <= out <= side:
        raise ValueError(f"crop size must be in [1, {side}], got {size}")
    frac = out / side  # the crop's share of the face, in grid coordinates

    def u(lo: float, hi: float) -> torch.Tensor:
        return lo + (hi - lo) * torch.rand(n, generator=gen)

    angle = u(-10.0, 10.0) * (math.pi / 180.0)
    scale = u(0.9, 1.1)
    flip = torch.where(torch.rand(n, generator=gen) < 0.5, -1.0, 1.0)
    cos, sin = frac * torch.cos(angle) / scale, frac * torch.sin(angle) / scale
    reach = 1.0 - frac  # where the crop may sit
    theta = torch.stack(
        [
            torch.stack([cos * flip, -sin, u(-0.08, 0.08) + u(-reach, reach)], dim=1),
            torch.stack([sin * flip, cos, u(-0.08, 0.08) + u(-reach, reach)], dim=1),
        ],
        dim=1,
    )
    grid = F.affine_grid(theta, [n, x.shape[1], out, out], align_corners=False)
    y = F.grid_sample(x, grid, mode="bilinear", padding_mode="border", align_corners=False)
    contrast = u(0.8, 1.2).view(n, 1, 1, 1)
    brightness = u(-0.15, 0.15).view(n, 1, 1, 1)
    return torch.clamp(y * contrast + brightness, -1.0, 1.0)
