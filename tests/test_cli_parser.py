"""The command line builds only the parser of the command it names: the same parser."""

from __future__ import annotations

import pytest

from shaftpad.cli import build_parser, main


def _subparsers(parser):
    (sub,) = [a for a in parser._actions if a.dest == "command"]
    return sub.choices


FULL = _subparsers(build_parser())


@pytest.mark.parametrize("command", sorted(FULL))
def test_a_command_alone_has_the_whole_parsers_arguments(command):
    alone = _subparsers(build_parser(command))
    assert list(alone) == [command]
    assert alone[command].format_help() == FULL[command].format_help()


def test_an_unknown_command_is_told_the_whole_list(capsys):
    assert main(["simulate", "x.toml"]) == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'simulate'" in err
    assert all(name in err for name in FULL)
