"""The device emulator: an :class:`~.board.EmulatedBoard` served on a real pseudo-terminal.

``Emulator(recording).start()`` opens a pty (``os.openpty``, the board's end in raw mode via
``tty.setraw``) and serves it from a thread: host commands are parsed with the
:class:`~.parser.FrameParser` in device role and answered, data frames are written in real
time (formats §1). The host opens :attr:`Emulator.path` like a USB serial port.

``link`` gives a stable path (a symlink to the pty, as udev gives ``/dev/serial/by-id``):
:meth:`unplug` closes the pty and removes the link, as pulling the USB cable removes the
device; :meth:`plug` opens a new pty behind the same link, with a board that starts
disconnected, as a board powering up does.

The emulator keeps its own handle on the host's end open, so a host that closes and reopens
the port does not make the pty hang up. When the host does not read, at most
``max_backlog`` bytes wait; data frames beyond that are dropped (the host sees a counter
gap), as a full USB FIFO drops them.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import select
import threading
import time
import tty
from collections.abc import Callable
from pathlib import Path

from ..samples import Recording
from . import protocol as p
from .board import BoardIdentity, EmulatedBoard
from .errors import EmulatorError
from .parser import IDLE_S, FrameParser

MAX_BACKLOG = 16 * 1024
TICK_S = 0.005


class Emulator:
    """A pty-served emulated board; use as a context manager or call :meth:`close`."""

    def __init__(self, recording: Recording, *, loop: bool = False,
                 link: str | Path | None = None, max_backlog: int = MAX_BACKLOG,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.recording = recording
        self.loop = loop
        self.link = None if link is None else Path(link)
        self.max_backlog = max_backlog
        self._clock = clock
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._master = self._slave = -1
        self._tty_name = ""
        self._out = bytearray()
        self._parser = FrameParser("device")
        #: Its own MCU id, as every real board has: a host can tell it from another board.
        self.identity = BoardIdentity(mcu_id=secrets.token_bytes(12))
        self.board = EmulatedBoard(recording, loop=loop, identity=self.identity)
        self.frames_sent = 0
        self.frames_dropped = 0
        self.commands = 0
        self._last_read = 0.0
        #: Why serving stopped, if it failed (the pty is then unplugged).
        self.failure: str | None = None

    # --- life cycle ---------------------------------------------------------------------

    @property
    def path(self) -> str:
        """What a host opens: the link if there is one, else the pty's name."""
        return str(self.link) if self.link is not None else self._tty_name

    @property
    def plugged(self) -> bool:
        return self._master >= 0

    def start(self) -> str:
        """Open the pty and start serving; returns :attr:`path`."""
        if self._thread is not None:
            raise EmulatorError("the emulator is already running")
        self.plug()
        self._thread = threading.Thread(target=self._serve, name="inemo-emulator", daemon=True)
        self._thread.start()
        return self.path

    def plug(self) -> None:
        """A new pty (and link), with a fresh, disconnected board."""
        with self._lock:
            if self.plugged:
                return
            try:
                master, slave = os.openpty()
            except OSError as exc:
                raise EmulatorError(f"cannot open a pseudo-terminal ({exc.strerror})") \
                    from None
            tty.setraw(slave)
            os.set_blocking(master, False)
            self._master, self._slave = master, slave
            self._tty_name = os.ttyname(slave)
            self._out.clear()
            self._parser = FrameParser("device")
            self.board = EmulatedBoard(self.recording, loop=self.loop, identity=self.identity)
            self._make_link()

    def unplug(self) -> None:
        """Close the pty and remove the link: the host's port vanishes."""
        with self._lock:
            self._remove_link()
            for fd in (self._master, self._slave):
                if fd >= 0:
                    with contextlib.suppress(OSError):
                        os.close(fd)
            self._master = self._slave = -1

    def close(self) -> None:
        """Stop serving and unplug (idempotent)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        self.unplug()

    def serve_forever(self) -> None:
        """Block until :meth:`close` is called from elsewhere (or a signal interrupts)."""
        while not self._stop.wait(0.2):
            pass

    def __enter__(self) -> Emulator:
        if self._thread is None:
            self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- serving ------------------------------------------------------------------------

    def _serve(self) -> None:
        try:
            self._serve_loop()
        except Exception as exc:  # never die silently in a thread: record and unplug
            self.failure = f"{type(exc).__name__}: {exc}"
            self.unplug()

    def _serve_loop(self) -> None:
        while not self._stop.is_set():
            if not self.plugged:
                self._stop.wait(TICK_S * 4)
                continue
            master = self._master
            writing = [master] if self._out else []
            try:
                readable, _, _ = select.select([master], writing, [], TICK_S)
            except (OSError, ValueError):  # unplugged meanwhile
                continue
            with self._lock:
                if master != self._master:
                    continue
                if readable:
                    self._read_commands()
                elif self._parser.pending and self._clock() - self._last_read >= IDLE_S:
                    self._answer(self._parser.drain())
                self._queue_data()
                self._write()

    def _read_commands(self) -> None:
        try:
            data = os.read(self._master, 4096)
        except OSError:  # nothing to read, interrupted, or EIO: nobody on the other end
            return
        self._last_read = self._clock()
        self._answer(self._parser.feed(data))

    def _answer(self, frames: list[p.Frame]) -> None:
        now = self._clock()
        for frame in frames:
            self.commands += 1
            for answer in self.board.handle(frame, now):
                self._out += answer.encode()

    def _queue_data(self) -> None:
        for encoded in self.board.due(self._clock()):
            if len(self._out) + len(encoded) > self.max_backlog:
                self.frames_dropped += 1
                continue
            self._out += encoded
            self.frames_sent += 1

    def _write(self) -> None:
        if not self._out:
            return
        try:
            written = os.write(self._master, self._out)
        except OSError:  # the pty is full, interrupted, or gone
            return
        del self._out[:written]

    # --- link ---------------------------------------------------------------------------

    def _make_link(self) -> None:
        if self.link is None:
            return
        if self.link.exists() and not self.link.is_symlink():
            # only a link (ours, left by a run that died) is replaced, never a file
            raise EmulatorError(f"cannot create the link {self.link}: something that is not "
                                "a symbolic link is there already")
        temporary = self.link.with_name(f".{self.link.name}.{os.getpid()}.tmp")
        try:
            with contextlib.suppress(FileNotFoundError):
                temporary.unlink()
            temporary.symlink_to(self._tty_name)
            os.replace(temporary, self.link)
        except OSError as exc:
            raise EmulatorError(f"cannot create the link {self.link} -> {self._tty_name} "
                                f"({exc.strerror or exc})") from None

    def _remove_link(self) -> None:
        if self.link is not None and self.link.is_symlink():
            with contextlib.suppress(OSError):
                self.link.unlink()

