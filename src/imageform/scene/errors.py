"""The one error of a scene file or dict that does not follow the contract (``docs/scene-format.md``)."""

__all__ = ["SceneError"]


class SceneError(ValueError):
    """A scene file or dict that does not follow the contract: one line naming the key, its value and what is
    valid."""
