"""``pdr emulate`` as the lead wires it: add_parser registers a subcommand with a func."""

from __future__ import annotations

import argparse
from pathlib import Path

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


def test_a_link_over_a_file_is_refused_and_the_file_kept(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    precious = tmp_path / "notes.txt"
    precious.write_text("keep me")
    walk = Path(__file__).resolve().parents[2] / "recordings" / "exp1-building-b.txt"
    assert cli.main([str(walk), "--link", str(precious)]) == 2
    assert "not a symbolic link" in capsys.readouterr().err
    assert precious.read_text() == "keep me"
