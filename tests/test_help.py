"""The command line's help says what the tool and each command do; refusals name the nearest valid name."""

import pytest

from imageform.cli import DESCRIPTION, build_parser
from imageform.commands import COMMANDS


def help_of(*command):
    parser = build_parser()
    if not command:
        return parser.format_help()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return sub.choices[command[0]].format_help()


def test_the_top_level_help_says_what_the_tool_does_and_lists_every_command():
    text = help_of()
    assert "The ``imageform`` command" not in text
    assert DESCRIPTION.split()[0] in text and "renders" in text and "validate" in text
    assert len(DESCRIPTION) > 300
    for command in COMMANDS:
        assert f"\n    {command}" in text, command


@pytest.mark.parametrize("command", ["example", "variants", "validate", "figures", "demo", "preview"])
def test_these_commands_have_a_description_paragraph(command):
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    description = sub.choices[command].description
    assert description and len(description) > 120, command


def test_validate_quick_says_the_measured_time():
    """The quick validation took 4.5 min on an idle 2-core machine: the help once said 3."""
    text = " ".join(help_of("validate").split())
    assert "about 5 minutes" in text and "3 minutes" not in text


def test_options_say_what_they_do_and_their_default():
    figures = " ".join(help_of("figures").split())
    assert "-o OUTPUT, --output OUTPUT figure folder (default renders/figures)" in figures
    validate = " ".join(help_of("validate").split())
    assert "-o OUTPUT, --output OUTPUT" in validate and "--list" in validate and "validate --list" in validate
    for command in ("render", "simulate", "focus", "colorchecker", "emva1288"):
        text = " ".join(help_of(command).split())
        spp = text[text.index("--spp SPP samples per pixel"):][:200]
        assert "default: the scene file's [render].spp" in spp, command


def test_lens_says_it_reads_zmx_and_writes_psf_and_mtf():
    text = " ".join(help_of("lens").split())
    assert ".zmx" in text and "PSF" in text and "MTF" in text


def test_preview_options():
    text = " ".join(help_of("render").split())
    assert "--no-preview" in text and "--preview accepted, changes nothing" in text


class TestSuggestions:
    def test_a_mistyped_command(self, cli_in_process):
        r = cli_in_process("rendr", "x.toml")
        assert r.returncode == 2 and "(did you mean `render`?)" in r.stderr

    def test_a_mistyped_option(self, cli_in_process):
        r = cli_in_process("render", "x.toml", "--sppp", "4")
        assert r.returncode == 2 and "unrecognized arguments: --sppp 4 (did you mean `--spp`?)" in r.stderr

    def test_a_mistyped_experiment(self, cli_in_process):
        r = cli_in_process("validate", "--only", "pinhole_spot")
        assert r.returncode == 2 and "(did you mean `pinhole_spots`?)" in r.stderr and "validate --list" in r.stderr


def test_validate_list_names_every_experiment_and_its_claims(cli_in_process):
    from imageform.validate.registry import EXPERIMENTS

    r = cli_in_process("validate", "--list")
    assert r.returncode == 0
    for name, entry in EXPERIMENTS.items():
        assert f"{name}  [{entry.tier}]" in r.stdout
        assert all(c in r.stdout for c in entry.claims)
