"""Write ``src/imageform/scenes/focus/star.png`` and ``chart.png``: the autofocus and inverse-rendering charts.

1024 x 1024 pixels, each the area coverage from 4 x 4 supersampling (:func:`imageform.scene.builders.pattern_value`),
8-bit grey. ``star.png``: a 24-spoke Siemens star of radius 0.45 of the width on a grey surround (half the star's
contrast); its spokes hold every spatial frequency (sharpness at any blur), and it is the same at every scale
(autofocus: the magnification, which changes with the film distance, does not move its optimum). ``chart.png``: a
checkerboard of 14 periods, scale everywhere (inverse rendering: the magnification is fixed by every edge's
position, the blur by the squares' contrast, the brightness by the known luminances).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from imageform.scene.builders import pattern_value  # noqa: E402

PIXELS, SUB, SPOKES, PERIODS = 1024, 4, 24, 14
RADIUS = 0.45


def checker() -> np.ndarray:
    sub = (np.arange(SUB) + 0.5) / SUB
    x = ((np.arange(PIXELS)[:, None] + sub[None, :]).ravel() / PIXELS - 0.5)
    values = pattern_value({"type": "checker", "period": 1.0 / PERIODS, "low": 0.0, "high": 1.0}, x[None, :],
                           -x[:, None], 0.5, 0.5)
    return values.reshape(PIXELS, SUB, PIXELS, SUB).mean(axis=(1, 3))


def chart(radius: float = RADIUS) -> np.ndarray:
    sub = (np.arange(SUB) + 0.5) / SUB
    x = ((np.arange(PIXELS)[:, None] + sub[None, :]).ravel() / PIXELS - 0.5)
    y = -x
    star = pattern_value({"type": "siemens_star", "spokes": SPOKES, "low": 0.0, "high": 1.0}, x[None, :], y[:, None],
                         0.5, 0.5)
    inside = x[None, :] ** 2 + y[:, None] ** 2 <= radius**2
    values = np.where(inside, star, 0.5)
    n = PIXELS
    return values.reshape(n, SUB, n, SUB).mean(axis=(1, 3))


def main() -> None:
    import matplotlib.image

    for name, values in (("star.png", chart()), ("chart.png", checker())):
        out = Path(__file__).resolve().parents[1] / "src/imageform/scenes/focus" / name
        matplotlib.image.imsave(out, np.round(values * 255) / 255, cmap="gray", vmin=0.0, vmax=1.0)
        print(out)


if __name__ == "__main__":
    main()
