"""Pixel counts of the rendered videos' frames, shared by their tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np

MIN_COSINE = 0.99
"""Smallest cosine between a pixel's RGB and a shaded colour for the pixel to count as that colour's (white light
scales a colour, keeping its direction; the grey ground and sky are at most 0.95 from the robot's colours)."""
MIN_BRIGHTNESS = 40.0
"""Smallest RGB norm [0-255 scale] of a counted pixel (darker ones have no reliable colour)."""


def shaded_pixels(rgb: np.ndarray, rgba: tuple[float, ...]) -> int:
    """Pixels of an (H, W, 3) uint8 image of colour ``rgba`` under some white light (:data:`MIN_COSINE`)."""
    c = rgb.reshape(-1, 3).astype(float)
    t = np.asarray(rgba[:3]) / np.linalg.norm(rgba[:3])
    norm = np.linalg.norm(c, axis=-1)
    return int(((c @ t > MIN_COSINE * norm) & (norm > MIN_BRIGHTNESS)).sum())


def gif_frames(path: Path) -> list[np.ndarray]:
    """The RGB frames of a GIF."""
    from PIL import Image, ImageSequence

    with Image.open(path) as im:
        return [np.asarray(frame.convert("RGB")) for frame in ImageSequence.Iterator(im)]
