"""The one output-path check (:mod:`imageform.outputs`): an input is never an output, two outputs are two
files, and folders, FIFOs, foreign files and folders that cannot hold files are refused."""

import os
from pathlib import Path

import pytest

from imageform.outputs import Output, OutputError, check_outputs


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
