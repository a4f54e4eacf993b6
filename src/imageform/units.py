"""Units at the edges: scene files and reports use millimetres and degrees, the code SI (metres, radians)."""

__all__ = ["MM"]

MM = 1e-3
"""One millimetre in metres."""
