"""Progress output (:mod:`imageform.progress`): the live line at a terminal, whole lines in a log, nothing when
quiet; the texts a render and a sweep print."""

import io

import pytest

from imageform.progress import progress


class Terminal(io.StringIO):
    def isatty(self):
        return True


def run(total, **keys):
    stream = keys.pop("stream", io.StringIO())
    with progress(total, stream=stream, **keys) as bar:
        for _ in range(total):
            bar.advance()
    return stream.getvalue()


def test_a_render_bar_is_rewritten_in_place_and_ended():
    text = run(3, description="rendering", counter="pass {done}/{total}", bar_width=30, live=True)
    # 30 * 1 / 3 = 10 and 30 * 2 / 3 = 20 characters done
    assert text == ("\rrendering [##########....................] pass 1/3"
                    "\rrendering [####################..........] pass 2/3"
                    "\rrendering [##############################] pass 3/3\n")


def test_a_terminal_gets_the_live_line():
    assert run(2, description="sweep:", counter="{done}/{total} cases", stream=Terminal()) == \
        "\rsweep: 1/2 cases\rsweep: 2/2 cases\n"


@pytest.mark.parametrize("total, shown", [(25, [2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 25]),
                                          (5, [1, 2, 3, 4, 5])])
def test_a_log_gets_a_line_every_tenth_and_the_last(total, shown):
    """Every max(1, total // 10) steps (25 // 10 = 2; 5 // 10 = 0, so every step) and at the last."""
    text = run(total, description="sweep:", counter="{done}/{total} cases")
    assert text == "".join(f"sweep: {k}/{total} cases\n" for k in shown)


def test_quiet_writes_nothing():
    assert run(4, description="rendering", bar_width=30, live=True, quiet=True) == ""
