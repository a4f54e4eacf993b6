"""The one strict JSON writer (:mod:`imageform.jsonio`): non-finite numbers as strings, unknown types
refused, no other module writing JSON."""

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from imageform.jsonio import json_text, write_json_atomic

SRC = Path(__file__).resolve().parents[1] / "src" / "imageform"


def strict_loads(text):
    """A strict JSON reader: Python's default accepts NaN and Infinity, RFC 8259 does not."""
    def refuse(name):
        raise ValueError(f"not JSON: {name}")
    return json.loads(text, parse_constant=refuse)


class TestStrictJson:
    def test_non_finite_numpy_and_paths(self, tmp_path):
        data = {"a": math.inf, "b": -np.inf, "c": np.float32(np.nan), "d": np.arange(3), "e": tmp_path,
                "f": np.int64(7), "g": (np.bool_(True), None)}
        back = strict_loads(json_text(data))
        assert back == {"a": "inf", "b": "-inf", "c": "nan", "d": [0, 1, 2], "e": str(tmp_path), "f": 7,
                        "g": [True, None]}
        write_json_atomic(tmp_path / "x.json", data)
        assert strict_loads((tmp_path / "x.json").read_text()) == back

    def test_unknown_types_are_refused(self):
        with pytest.raises(TypeError, match="object cannot be written as JSON"):
            json_text({"x": object()})

    def test_no_other_module_writes_json(self):
        """Every JSON the package writes goes through imageform.jsonio: no ``json.dump(`` anywhere else, and
        ``json.dumps(`` only in a plugin's debug ``to_string``."""
        offenders = []
        for path in SRC.rglob("*.py"):
            if path.name == "jsonio.py":
                continue
            for number, line in enumerate(path.read_text().splitlines(), 1):
                if re.search(r"\bjson\.dump\(", line) or (re.search(r"\bjson\.dumps\(", line)
                                                           and "to_string" not in lines_before(path, number)):
                    offenders.append(f"{path.relative_to(SRC)}:{number}: {line.strip()}")
        assert not offenders, offenders


def lines_before(path, number, n=2):
    lines = path.read_text().splitlines()
    return "\n".join(lines[max(0, number - 1 - n):number])
