"""A small stand-in validation report (report.json's dict, its figures on disk): the page is built from it
without rendering anything."""

from pathlib import Path

import numpy as np

from imageform.image import png_bytes


def _figure(path: Path, level: int) -> str:
    path.parent.mkdir(parents=True, exist_ok=True)
    pixels = np.full((40, 60), level, np.uint8)
    pixels[10:30, 20:40] = 255 - level
    path.write_bytes(png_bytes(pixels, {}))
    return f"figures/{path.name}"


def _check(id, status, measured, predicted, evidence="render", figure="", **more):
    row = {"id": id, "title": f"claim {id}", "status": status, "predicted": predicted, "measured": measured,
           "unit": "mm", "tolerance": 0.01, "stderr": 0.001, "as_printed": "", "correct": "", "printed_value": None,
           "evidence": evidence, "evidence_note": "", "approximation_error": None, "model_error": 0.0, "k": 4.07,
           "measurement": id, "figure": figure, "extra": {}}
    row.update(more)
    return row


def standin_report(folder) -> dict:
    """Five claims (confirmed, erratum by render and by derivation, failed, skipped), two figures; the erratum
    ids are real ones of docs/errata.md (``eq14`` is E4's check, ``eq9`` E3's)."""
    folder = Path(folder)
    blur = _figure(folder / "figures" / "blur_vs_distance.png", 40)
    falloff = _figure(folder / "figures" / "falloff.png", 90)
    checks = [
        _check("eq5", "confirmed", 0.2501, 0.25, figure=blur),
        _check("eq14", "erratum", -0.333, -0.333, figure=blur, printed_value=0.333, as_printed="M = +S_I/S_O",
               correct="M = -S_I/S_O"),
        _check("eq9", "erratum", 3.0, 4.0, evidence="derivation", figure=falloff, as_printed="cos^3",
               correct="cos^4", evidence_note="the printed form predicts nothing that can be rendered"),
        _check("eq4", "failed", 1.5, 1.0, figure=falloff, title="a <b>title</b> with markup & an ampersand"),
        {**_check("lens_optiland", "skipped", None, None), "unit": "",
         "evidence_note": "optiland is not installed (pip install optiland)"},
    ]
    return {"version": "test", "seconds": 12.0, "quick": True,
            "summary": {"claims": 4, "measurements": 4, "statuses": {"confirmed": 1, "erratum": 2, "failed": 1,
                                                                      "skipped": 1},
                        "skipped": 1, "errata_by_evidence": {"render": 1, "derivation": 1}, "k": 4.07,
                        "family_rate": 0.01},
            "checks": checks}
