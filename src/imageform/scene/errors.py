"""The one error of a scene file or dict that does not follow the contract (``docs/scene-format.md``), and the
warning of a scene that renders but probably not as its author meant."""

__all__ = ["SceneError", "SceneWarning"]


class SceneError(ValueError):
    """A scene file or dict that does not follow the contract: one line naming the key, its value and what is
    valid."""

class SceneWarning(UserWarning):
    """A scene that renders, but not what its author probably wants (black film, camera inside an object)."""
