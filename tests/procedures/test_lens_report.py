"""``imageform lens -o DIR``: the folder is checked before any work, and the report is strict JSON."""

import json

import pytest

from imageform.cli import main
from imageform.resources import lens_path

LENS = str(lens_path("dgauss.50mm.dat"))


def strict(text):
    return json.loads(text, parse_constant=lambda name: (_ for _ in ()).throw(ValueError(name)))


def test_a_foreign_first_order_json_is_not_taken_for_a_report(tmp_path, capsys):
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "first_order.json").write_text('{"mine": 1}')
    assert main(["lens", LENS, "-o", str(folder)]) == 2
    assert "holds no lens report" in capsys.readouterr().err
    assert (folder / "first_order.json").read_text() == '{"mine": 1}'


@pytest.mark.slow    # the whole `imageform lens` report, several times (the fast tier's budget)
def test_the_report_is_strict_json_and_a_rerun_replaces_it(tmp_path, capsys):
    folder = tmp_path / "out"
    assert main(["lens", LENS, "-o", str(folder), "--f-number", "8"]) == 0
    first = strict((folder / "first_order.json").read_text())
    assert first["first_order"]["f_number"] == pytest.approx(8.0)
    assert main(["lens", LENS, "-o", str(folder), "--f-number", "4"]) == 0      # its own report: replaced
    assert strict((folder / "first_order.json").read_text())["first_order"]["f_number"] == pytest.approx(4.0)


def test_an_unwritable_folder_is_refused_before_work(capsys):
    assert main(["lens", LENS, "-o", "/proc/imageform-lens"]) != 0
    err = capsys.readouterr().err
    assert "--output" in err and "/proc" in err and "Traceback" not in err


@pytest.mark.slow    # the whole `imageform lens` report, several times (the fast tier's budget)
def test_a_failed_report_leaves_the_previous_one_whole(tmp_path, monkeypatch, capsys):
    """The report is written in a hidden folder and moved into place: a failure while drawing (here the last
    figure) leaves the previous report as it was and no partial folder."""
    from imageform.procedures import lens_report as lens_figures

    folder = tmp_path / "out"
    assert main(["lens", LENS, "-o", str(folder), "--f-number", "8"]) == 0
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    real = lens_figures.save_figure

    def failing(fig, where, name):
        if name == "relative_illumination":
            raise OSError("disk full")
        return real(fig, where, name)

    monkeypatch.setattr(lens_figures, "save_figure", failing)
    assert main(["lens", LENS, "-o", str(folder), "--f-number", "4"]) != 0
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
