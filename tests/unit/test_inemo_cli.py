"""``pdr emulate`` as the lead wires it: add_parser registers a subcommand with a func."""

from __future__ import annotations

import argparse

import pytest

from pdr.inemo import cli


def build() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pdr")
    sub = parser.add_subparsers(dest="command", required=True)
    cli.add_parser(sub)
    return parser


def test_add_parser_registers_emulate() -> None:
    args = build().parse_args(["emulate", "walk.tsv", "--loop", "--link", "/tmp/ttyX"])
    assert args.func is cli.cmd_emulate
    assert (args.recording, args.loop, args.link, args.format) == ("walk.tsv", True,
                                                                   "/tmp/ttyX", "auto")
    defaults = build().parse_args(["emulate", "walk.tsv"])
    assert defaults.loop is False and defaults.link is None


def test_a_missing_recording_is_a_pdr_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["/nonexistent/walk.tsv"]) == 2
    assert "no such file or folder" in capsys.readouterr().err
