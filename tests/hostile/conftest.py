"""Helpers of the hostile round: a tiny scene, the CLI in this process, and what a one-line refusal is."""

import copy
import tomllib  # noqa: F401  (kept for the test modules' readers)

import pytest
import tomli_w

TINY = {
    "render": {"spp": 1, "seed": 0},
    "camera": {"type": "pinhole", "aperture_diameter": 0.5, "image_distance": 50,
               "film": {"width": 8, "height": 8, "pixels": [16, 16]}},
    "objects": [{"type": "plane", "center": [0, 0, 500], "size": [400, 400], "luminance": 100}],
}


def tiny(**changes):
    """The tiny scene as a dict, with dotted keys changed (a value of ``DELETE`` removes the key)."""
    scene = copy.deepcopy(TINY)
    for dotted, value in changes.items():
        parts = dotted.split("__")
        node = scene
        for part in parts[:-1]:
            node = node[int(part)] if isinstance(node, list) else node.setdefault(part, {})
        last = parts[-1]
        if value is DELETE:
            del node[last]
        elif isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = value
    return scene


DELETE = object()


def write_scene(path, scene):
    path.write_bytes(tomli_w.dumps(scene).encode())
    return path


def one_line_refusal(done, *words, status=2):
    """The command refused in one line naming every word, with ``status``, and no traceback."""
    err = done.stderr.strip()
    assert "Traceback" not in err, err[-800:]
    assert done.returncode == status, (done.returncode, err[-800:])
    lines = [line for line in err.splitlines() if line.startswith("imageform: error")]
    assert len(lines) == 1 and len(err.splitlines()) <= 2, err[-800:]
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


@pytest.fixture
def scene_file(tmp_path):
    def make(scene=None, name="scene.toml", **changes):
        return write_scene(tmp_path / name, scene if scene is not None else tiny(**changes))
    return make
