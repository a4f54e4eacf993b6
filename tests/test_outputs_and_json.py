"""The two principles enforced in one place each: one output-path check (:mod:`imageform.outputs`) and one
strict JSON writer (:mod:`imageform.jsonio`)."""

import json
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from imageform.jsonio import json_text, write_json_atomic
from imageform.outputs import Output, OutputError, check_outputs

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


class TestOutputCheck:
    def test_an_input_is_never_an_output(self, tmp_path):
        scene = tmp_path / "s.toml"
        scene.write_text("x")
        with pytest.raises(OutputError, match=r"^output = .* is an input of this command"):
            check_outputs([Output(scene, "output")], [scene], force=True)

    def test_two_outputs_are_two_files(self, tmp_path):
        with pytest.raises(OutputError, match=r"^--raw = .* is the same file as output"):
            check_outputs([Output(tmp_path / "a.exr", "output"), Output(tmp_path / "sub/../a.exr", "--raw")])

    def test_directory_fifo_and_foreign_files(self, tmp_path):
        (tmp_path / "d").mkdir()
        with pytest.raises(OutputError, match="is a directory"):
            check_outputs([Output(tmp_path / "d", "output")])
        os.mkfifo(tmp_path / "fifo")
        with pytest.raises(OutputError, match="is not a regular file"):
            check_outputs([Output(tmp_path / "fifo", "output")], force=True)
        foreign = tmp_path / "f.exr"
        foreign.write_text("someone else's")
        with pytest.raises(OutputError, match=r"exists and was not written by imageform.*--force"):
            check_outputs([Output(foreign, "output")])
        assert check_outputs([Output(foreign, "output")], force=True) == [foreign]
        assert check_outputs([Output(foreign, "output", ours=lambda p: True)]) == [foreign]
        assert foreign.read_text() == "someone else's"          # checking never writes

    @pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs /proc")
    def test_a_folder_that_refuses_files_is_refused_even_for_root(self):
        with pytest.raises(OutputError, match=r"folder '/proc' is not writable"):
            check_outputs([Output(Path("/proc/x.exr"), "output")])

    def test_a_folder_under_a_file_cannot_be_created(self, tmp_path):
        (tmp_path / "file").write_text("")
        with pytest.raises(OutputError, match="cannot be created"):
            check_outputs([Output(tmp_path / "file" / "sub" / "x.exr", "output")])
        assert not list(tmp_path.glob(".imageform-probe-*"))
