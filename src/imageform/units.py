"""Units at the edges: scene files and reports use millimetres and degrees, the code SI (metres, radians).

Mitsuba stores geometry in float32. Its intersection and bounding-box code forms squared lengths, which overflow
float32 (3.4e38) beyond ``sqrt(3.4e38) = 1.8e19`` m, and a coordinate keeps its 24 significant bits only above
``2^-126 * 2^24``; scene lengths outside that range are refused (:data:`MAX_SCENE_LENGTH`,
:data:`MIN_SCENE_LENGTH`). Film values are float32 too: a radiance above :data:`MAX_RADIANCE` could overflow a
pixel's sum of ``2^24`` samples of at most ``pi L`` each.
"""

import math

__all__ = ["MM", "MAX_SCENE_LENGTH", "MIN_SCENE_LENGTH", "MAX_RADIANCE"]

MM = 1e-3
"""One millimetre in metres."""

_FLOAT32_MAX = 3.4028234663852886e38
MAX_SCENE_LENGTH = math.sqrt(_FLOAT32_MAX)
"""The largest scene length (m) whose square float32 holds."""
MIN_SCENE_LENGTH = 2.0 ** -126 * 2.0 ** 24
"""The smallest scene length (m) that float32 holds to its 24 significant bits."""
MAX_RADIANCE = _FLOAT32_MAX / (math.pi * 2.0 ** 24)
"""The largest radiance (or luminance) whose film sum over 2^24 samples float32 holds."""
