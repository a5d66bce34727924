"""The ground's heightfields: fractal (multi-octave Perlin) noise sampled on a regular grid.

Supplementary section 3: 2 octaves, lacunarity 2.0, gain 0.25, frequency 10, amplitude 0.15 m. Octave ``k`` has
``frequency * lacunarity**k`` noise cells per metre and amplitude ``amplitude * gain**k``; each octave's Perlin value
is remapped from [-1, 1] to [0, 1] before scaling, as the authors' terrain does, so the raw noise lies in
[0, amplitude * sum_k gain**k] (mean about half of that).

- ``kind rough`` (the paper's ground): the noise over the whole field, shifted to zero mean so the robot stands, on
  average, where it would on flat ground (the EE-goal frame sits at a fixed world height).
- ``kind reference`` (the authors' released field, reference_impl section 6.1): the raw noise, not shifted, on a
  strip at the field's back edge, exactly 0 ahead of it; the strip stands above the flat ground, a ledge at
  :meth:`~legged_manip.sim.config.TerrainCfg.ledge_x`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from legged_manip.sim.config import TerrainCfg


def _fade(t: np.ndarray) -> np.ndarray:
    """Quintic fade curve 6t^5 - 15t^4 + 10t^3 of Perlin's improved noise."""
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


def perlin_2d(x: np.ndarray, y: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Gradient (Perlin) noise at points given in lattice units, in about [-1, 1].

    Args:
        x: Sample x coordinates in lattice cells, any shape.
        y: Sample y coordinates in lattice cells, same shape as ``x``.
        rng: Source of the random unit gradients (one per lattice corner).

    Returns:
        Noise values of the shape of ``x``.
    """
    x0 = np.floor(x).astype(np.int64)
    y0 = np.floor(y).astype(np.int64)
    nx, ny = int(x0.max()) + 2, int(y0.max()) + 2
    angles = rng.uniform(0.0, 2.0 * np.pi, size=(nx, ny))
    gx, gy = np.cos(angles), np.sin(angles)
    fx, fy = x - x0, y - y0

    def corner(dx: int, dy: int) -> np.ndarray:
        ix, iy = x0 + dx, y0 + dy
        return gx[ix, iy] * (fx - dx) + gy[ix, iy] * (fy - dy)

    u, v = _fade(fx), _fade(fy)
    bottom = corner(0, 0) * (1.0 - u) + corner(1, 0) * u
    top = corner(0, 1) * (1.0 - u) + corner(1, 1) * u
    # A 2-D Perlin value lies in [-sqrt(2)/2, sqrt(2)/2]; scale to [-1, 1].
    return np.sqrt(2.0) * (bottom * (1.0 - v) + top * v)


def level_scale(cfg: TerrainCfg, y: np.ndarray) -> np.ndarray:
    """Roughness scale in [0, 1] at world ``y`` [m] (``cfg.levels`` rows along y): ``k / (levels - 1)`` on the
    plateau of band k, linear over ``level_blend`` around each border between bands; 1 everywhere for one level."""
    y = np.asarray(y, dtype=np.float64)
    if cfg.levels == 1:
        return np.ones_like(y)
    width, half_plateau = cfg.band_width(), 0.5 * (cfg.band_width() - cfg.level_blend)
    centres = -0.5 * cfg.size[1] + (np.arange(cfg.levels) + 0.5) * width
    knots = np.stack((centres - half_plateau, centres + half_plateau), axis=-1).reshape(-1)
    values = np.repeat(np.arange(cfg.levels) / (cfg.levels - 1), 2)
    return np.interp(y, knots, values)


def level_centre_y(cfg: TerrainCfg, level: int) -> float:
    """World y [m] of the middle of curriculum row ``level`` (0: the flattest)."""
    return -0.5 * cfg.size[1] + (level + 0.5) * cfg.band_width()


def fractal_noise(cfg: TerrainCfg) -> np.ndarray:
    """Raw fractal noise [m] on the field's grid, indexed ``[iy, ix]`` (rows along y, columns along x), float64.

    The grid spans ``[-size_x/2, size_x/2] x [-size_y/2, size_y/2]`` with ``horizontal_scale`` spacing. Each octave
    adds ``amp_k * (noise + 1) / 2``, so the values lie in [0, amplitude * sum_k gain**k]; nothing is shifted or
    scaled by rows.
    """
    rng = np.random.default_rng(cfg.seed)
    ncol = round(cfg.size[0] / cfg.horizontal_scale) + 1
    nrow = round(cfg.size[1] / cfg.horizontal_scale) + 1
    xs = np.linspace(0.0, cfg.size[0], ncol)
    ys = np.linspace(0.0, cfg.size[1], nrow)
    xx, yy = np.meshgrid(xs, ys)  # (nrow, ncol): rows along y
    heights = np.zeros_like(xx)
    for octave in range(cfg.octaves):
        freq = cfg.frequency * cfg.lacunarity**octave
        amp = cfg.amplitude * cfg.gain**octave
        noise = perlin_2d(xx * freq, yy * freq, rng)
        heights += amp * 0.5 * (noise + 1.0)
    return heights


def ledge_column(cfg: TerrainCfg) -> int:
    """Index of the first grid column at or past the ledge (world x >= ``cfg.ledge_x()``): the columns before it
    are the rough strip of ``kind reference``, it and the ones after it the flat ground."""
    return math.ceil(cfg.strip_length / cfg.horizontal_scale - 1e-6)


def reference_heights(cfg: TerrainCfg) -> np.ndarray:
    """Heights [m] of the authors' released field on the grid of :func:`fractal_noise`, indexed ``[iy, ix]``.

    The columns before :func:`ledge_column` (the strip, ``strip_length`` from the field's back edge) keep the raw
    noise, non-negative and not shifted (with the paper's two octaves: 0.02-0.17 m, mean about 0.094 m, the
    authors' measured values); every column from the ledge on is exactly 0. Going forward (+x), the ground drops
    at the ledge by the noise's height there.
    """
    heights = fractal_noise(cfg)
    heights[:, ledge_column(cfg):] = 0.0
    return heights.astype(np.float32)


def fractal_heights(cfg: TerrainCfg) -> np.ndarray:
    """Heights [m] of the ground of ``cfg.kind`` (``rough`` or ``reference``) on its grid, indexed ``[iy, ix]``
    (rows along y, columns along x), float32.

    The grid spans ``[-size_x/2, size_x/2] x [-size_y/2, size_y/2]`` with ``horizontal_scale`` spacing. ``rough``:
    the noise of :func:`fractal_noise` shifted to zero mean; with ``cfg.levels > 1`` it is then scaled row by row
    (:func:`level_scale`). ``reference``: :func:`reference_heights`.
    """
    if cfg.kind == "reference":
        return reference_heights(cfg)
    heights = fractal_noise(cfg)
    heights = heights - heights.mean()
    if cfg.levels > 1:
        ys = np.linspace(0.0, cfg.size[1], heights.shape[0])
        heights = heights * level_scale(cfg, ys - 0.5 * cfg.size[1])[:, None]
    return heights.astype(np.float32)


@dataclass
class TerrainSampler:
    """Ground height under world xy points, by bilinear interpolation of the grid (torch, on the sim device).

    Flat ground is a zero-height sampler. Points outside the grid take the height of the nearest edge.
    """

    heights: torch.Tensor
    """(nrow, ncol) heights [m], rows along y."""
    half_extent: tuple[float, float]
    """Half size of the grid [m] in x and y; the grid is centred on the world origin."""

    @classmethod
    def flat(cls, device: str | torch.device) -> TerrainSampler:
        """A sampler of flat ground at z = 0."""
        return cls(torch.zeros(2, 2, device=device), (1.0, 1.0))

    @property
    def is_flat(self) -> bool:
        """Whether every height is zero."""
        return bool(torch.all(self.heights == 0.0))

    def height_at(self, xy: torch.Tensor) -> torch.Tensor:
        """Ground height [m] at world positions ``xy`` of shape (..., 2); returns shape (...)."""
        nrow, ncol = self.heights.shape
        hx, hy = self.half_extent
        xy = torch.nan_to_num(xy, nan=0.0, posinf=hx, neginf=-hx)
        gx = ((xy[..., 0] + hx) / (2.0 * hx) * (ncol - 1)).clamp(0.0, ncol - 1.000001)
        gy = ((xy[..., 1] + hy) / (2.0 * hy) * (nrow - 1)).clamp(0.0, nrow - 1.000001)
        ix, iy = gx.floor().long(), gy.floor().long()
        fx, fy = gx - ix, gy - iy
        h = self.heights
        h00, h01 = h[iy, ix], h[iy, ix + 1]
        h10, h11 = h[iy + 1, ix], h[iy + 1, ix + 1]
        return (h00 * (1 - fx) + h01 * fx) * (1 - fy) + (h10 * (1 - fx) + h11 * fx) * fy

    def in_bounds(self, xy: torch.Tensor, margin: float = 0.0) -> torch.Tensor:
        """Whether world positions ``xy`` (..., 2) lie on the grid at least ``margin`` [m] from its edge."""
        hx, hy = self.half_extent
        return (xy[..., 0].abs() <= hx - margin) & (xy[..., 1].abs() <= hy - margin)
