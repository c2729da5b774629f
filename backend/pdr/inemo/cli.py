"""``pdr emulate RECORDING [--loop]``: serve a recording as an iNEMO V2 board on a pty.

The first line of standard output is the tty path a host opens (the ``--link`` path when
given); the emulator then serves the host (connect, output modes and rates, start/stop, in
real time, formats §1) until interrupted (Ctrl-C or SIGTERM), and exits with status 0.

:func:`add_parser` registers the subcommand on the ``pdr`` command's subparsers; this module
also runs on its own: ``python -m pdr.inemo.cli RECORDING [--loop]``.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence
from types import FrameType

from ..errors import PdrError


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``emulate`` on ``pdr``'s subparsers (sets ``func=cmd_emulate``)."""
    p = subparsers.add_parser("emulate", help="serve a recording as an iNEMO V2 board on a "
                              "pseudo-terminal (prints its path first)")
    _arguments(p)
    p.set_defaults(func=cmd_emulate)


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("recording", help="any recording pdr can read (file or folder)")
    p.add_argument("--loop", action="store_true", help="start over at the end of the recording")
    p.add_argument("--format", default="auto", help="recording format (auto: found from the "
                   "content)")
    p.add_argument("--link", help="also make this path a symlink to the tty (stable across "
                   "unplug/plug) and print it instead of the tty's name")


def cmd_emulate(args: argparse.Namespace) -> int:
    """Run the emulator until interrupted; returns the exit status."""
    from ..formats import read_recording
    from .emulator import Emulator

    recording = read_recording(args.recording, args.format)
    emulator = Emulator(recording, loop=args.loop, link=args.link)
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        path = emulator.start()
        print(path, flush=True)
        print(f"emulating {recording.source} ({recording.format}, {recording.duration_s:.1f} s"
              f"{', looped' if args.loop else ''}); Ctrl-C to stop", file=sys.stderr, flush=True)
        emulator.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        emulator.close()
        signal.signal(signal.SIGTERM, previous)
    return 0


def _interrupt(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m pdr.inemo.cli``: the emulate command alone."""
    parser = argparse.ArgumentParser(prog="pdr emulate", description=__doc__.splitlines()[0])
    _arguments(parser)
    args = parser.parse_args(argv)
    try:
        return cmd_emulate(args)
    except PdrError as exc:
        print(f"pdr emulate: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
