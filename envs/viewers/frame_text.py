"""Text drawn on video frames with Pillow: the status line (top left) and the colour legend (top right).

Sizes are in pixels and follow the frame height (a 10 px font at 360 px, never below 8 px).
Pillow is a dependency of matplotlib and imageio, so it is always installed with tailsitter.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np

RGBA = tuple[float, float, float, float]


def font_size(height: int) -> int:
    """Font size [px] for a frame ``height`` px tall."""
    return max(8, round(height / 36))


@lru_cache(maxsize=8)
def _font(size: int):
    from PIL import ImageFont

    return ImageFont.load_default(size=size)


def draw_status(frame: np.ndarray, text: str) -> np.ndarray:
    """``frame`` (H, W, 3) uint8 with ``text`` on a white box in the top-left corner."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    font = _font(font_size(frame.shape[0]))
    box = draw.textbbox((6, 4), text, font=font)
    draw.rectangle((box[0] - 3, box[1] - 2, box[2] + 3, box[3] + 2), fill=(255, 255, 255))
    draw.text((6, 4), text, fill=(0, 0, 0), font=font)
    return np.asarray(image)


@lru_cache(maxsize=8)
def legend_patch(entries: tuple[tuple[str, RGBA], ...], footer: tuple[str, ...], height: int) -> np.ndarray:
    """The legend as an RGB patch (h, w, 3) uint8: one row per entry, a colour swatch then its
    label, then the ``footer`` lines (e.g. the arrow scales), black on white."""
    from PIL import Image, ImageDraw

    size = font_size(height)
    font = _font(size)
    row, pad, swatch = size + 3, 4, size
    lines = [label for label, _ in entries] + list(footer)
    measure = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    text_w = max(measure.textbbox((0, 0), line, font=font)[2] for line in lines) if lines else 0
    w = pad + swatch + pad + text_w + pad
    h = pad + row * len(lines) + pad - 3
    image = Image.new("RGB", (w, h), (255, 255, 255))
    draw = ImageDraw.Draw(image)
    for i, (label, rgba) in enumerate(entries):
        y = pad + i * row
        color = tuple(round(255 * c) for c in rgba[:3])
        draw.rectangle((pad, y + 1, pad + swatch - 1, y + swatch), fill=color)
        draw.text((pad + swatch + pad, y), label, fill=(0, 0, 0), font=font)
    for j, line in enumerate(footer):
        draw.text((pad, pad + (len(entries) + j) * row), line, fill=(0, 0, 0), font=font)
    return np.asarray(image)


def legend_top(height: int) -> int:
    """First pixel row of the legend: below the status line."""
    return font_size(height) + 12


def draw_legend(frame: np.ndarray, entries: Sequence[tuple[str, RGBA]], footer: Sequence[str] = ()) -> np.ndarray:
    """``frame`` with the legend of ``entries`` (label, colour) and ``footer`` lines at its right
    edge, below the status line (clipped at the frame's bottom and left edges)."""
    patch = legend_patch(tuple((str(label), tuple(rgba)) for label, rgba in entries), tuple(footer), frame.shape[0])
    out = frame.copy()
    top = legend_top(frame.shape[0])
    h = min(patch.shape[0], frame.shape[0] - top)
    w = min(patch.shape[1], frame.shape[1] - 4)
    if h > 0 and w > 0:
        out[top: top + h, frame.shape[1] - 4 - w: frame.shape[1] - 4] = patch[:h, :w]
    return out
