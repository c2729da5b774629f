"""Load benchmark of the live server: N emulated handsets at 50 Hz, M WebSocket viewers.

``python -m pdr.server.bench [--handsets 200] [--viewers 20] [--seconds 20] [--json]``

The server runs as ``pdr serve`` in a process of its own (on a fresh data folder). The
handsets are emulated iNEMO boards (:class:`~pdr.inemo.board.EmulatedBoard`, the same as
``pdr emulate``) on real pseudo-terminals, all served by one thread of this process (a
thread per board, as :class:`~pdr.inemo.emulator.Emulator` has, would cost more than the
server); each is connected to the server through ``POST /api/devices`` like a real board.
The viewers are WebSocket clients of ``/ws/live`` in this process.

Printed figures:

* messages per second delivered to the viewers (all of them together) and steps per second;
* **frame-to-WebSocket latency**: from the moment this process wrote to the pty the data
  frame that completed a step (a step ends on the sample whose frame completes it) to the
  moment a viewer received the step, p50 / p99 / max over every viewer;
* server-side latency: from the server reading that frame (``received_at``) to the viewer;
* what was dropped: frames the boards could not write (the server did not read), and
  messages the hub dropped for slow viewers; the CPU used by the server process and by
  this one.

``--replay-hour`` instead measures a replay of a one-hour recording as fast as possible
over one WebSocket (the speed-up over real time).
"""

from __future__ import annotations

import argparse
import asyncio
import heapq
import json
import math
import os
import resource
import selectors
import subprocess
import sys
import tempfile
import threading
import time
import tty
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import numpy as np
from websockets.asyncio.client import connect

from ..inemo import protocol as p
from ..inemo.board import EmulatedBoard
from ..inemo.data import layout_of
from ..inemo.output_mode import OutputMode
from ..inemo.parser import FrameParser
from ..samples import Recording
from ..synthetic import walk

TOKEN = "bench-operator-token-0123456789"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


# --- the boards -----------------------------------------------------------------------------


@dataclass
class _Pty:
    master: int
    slave: int
    path: str
    board: EmulatedBoard
    parser: FrameParser = field(default_factory=lambda: FrameParser("device"))
    scheduled: bool = False


#: Most frames per board whose write time is kept (10 minutes at 50 Hz).
MAX_FRAMES = 30_000


class EmulatorFarm:
    """Many emulated boards on pseudo-terminals, served by one thread; the write time of
    every data frame goes to ``written`` (``count × MAX_FRAMES``, NaN until written)."""

    def __init__(self, recording: Recording, count: int,
                 written: np.ndarray | None = None) -> None:
        self.written = np.full((count, MAX_FRAMES), np.nan) if written is None else written
        self.boards: list[_Pty] = []
        self.selector = selectors.DefaultSelector()
        for index in range(count):
            master, slave = os.openpty()
            tty.setraw(slave)
            os.set_blocking(master, False)
            board = _Pty(master, slave, os.ttyname(slave), EmulatedBoard(recording, loop=True))
            self.boards.append(board)
            self.selector.register(master, selectors.EVENT_READ, index)
        self._heap: list[tuple[float, int]] = []
        self._stop: Any = threading.Event()
        self._frames: dict[tuple[OutputMode, int], bytes] = {}
        self.frames_dropped = 0

    @property
    def paths(self) -> list[str]:
        return [board.path for board in self.boards]

    def serve_until(self, stop: Any) -> None:
        """Serve in this thread until ``stop`` (an Event) is set."""
        self._stop = stop
        self._serve()

    def _serve(self) -> None:
        while not self._stop.is_set():
            now = time.monotonic()
            timeout = min(max(self._heap[0][0] - now, 0.0), 0.05) if self._heap else 0.05
            for key, _ in self.selector.select(timeout):
                self._commands(key.data)
            self._send_due()

    def _commands(self, index: int) -> None:
        board = self.boards[index]
        try:
            data = os.read(board.master, 4096)
        except (BlockingIOError, InterruptedError, OSError):
            return
        now = time.monotonic()
        for frame in board.parser.feed(data):
            answer = b"".join(a.encode() for a in board.board.handle(frame, now))
            self._write(board, answer)
        self._schedule(index)

    def _schedule(self, index: int) -> None:
        board = self.boards[index]
        state = board.board.state
        if state.acquiring and not board.scheduled:
            rate = state.mode.effective_rate_hz
            heapq.heappush(self._heap, (state.started_at + (state.sent + 1) / rate, index))
            board.scheduled = True

    def _send_due(self) -> None:
        now = time.monotonic()
        while self._heap and self._heap[0][0] <= now:
            _, index = heapq.heappop(self._heap)
            board = self.boards[index]
            board.scheduled = False
            first = board.board.state.sent
            frames = self._due(board.board, now)
            if frames:
                if self._write(board, b"".join(frames)):
                    last = min(first + len(frames), MAX_FRAMES)
                    self.written[index, min(first, MAX_FRAMES):last] = time.time()
                else:
                    self.frames_dropped += len(frames)
            self._schedule(index)

    def _due(self, board: EmulatedBoard, now: float) -> list[bytes]:
        """:meth:`EmulatedBoard.due`, with each frame encoded once for all boards (they all
        play the same recording, so frame k is the same bytes on every board)."""
        state = board.state
        if not (state.acquiring and state.connected):
            return []
        target = math.floor((now - state.started_at) * state.mode.effective_rate_hz + 1e-9)
        out = []
        while state.sent < target:
            key = (state.mode, state.sent)
            frame = self._frames.get(key)
            if frame is None:
                sample = board.sample(state.sent)
                assert sample is not None  # the boards loop
                frame = p.data_frame(layout_of(state.mode).encode(sample)).encode()
                self._frames[key] = frame
            out.append(frame)
            state.sent += 1
        return out

    def _write(self, board: _Pty, data: bytes) -> bool:
        try:
            written = os.write(board.master, data)
        except (BlockingIOError, InterruptedError, OSError):
            return False
        return written == len(data)


def _farm_process(count: int, shm_name: str, conn: Any, stop: Any) -> None:
    """Child process: the farm, its paths sent back, served until ``stop``."""
    from multiprocessing import shared_memory

    shm = shared_memory.SharedMemory(name=shm_name)
    written = np.ndarray((count, MAX_FRAMES), dtype=np.float64, buffer=shm.buf)
    recording = walk(duration_s=600.0, rate_hz=50.0, turn_rate_dps=2.0, noise=0.1).recording
    farm = EmulatorFarm(recording, count, written)
    conn.send(farm.paths)
    try:
        farm.serve_until(stop)
        conn.send(farm.frames_dropped)
    finally:
        for board in farm.boards:
            for fd in (board.master, board.slave):
                os.close(fd)
        del written
        shm.close()


@dataclass
class FarmHandle:
    paths: list[str]
    written: np.ndarray
    pid: int
    frames_dropped: int = 0  # known when the farm has stopped

    def cpu_seconds(self) -> float:
        return _cpu_of({self.pid})

    def written_at(self, index: int, frame: int) -> float | None:
        """Wall time at which board ``index`` wrote data frame ``frame`` (from 0)."""
        if 0 <= frame < MAX_FRAMES:
            value = float(self.written[index, frame])
            return value if math.isfinite(value) else None
        return None


@contextmanager
def farm_process(count: int) -> Iterator[FarmHandle]:
    """The boards in a process of their own (its CPU does not disturb the viewers)."""
    import multiprocessing
    from multiprocessing import shared_memory

    context = multiprocessing.get_context("spawn")
    shm = shared_memory.SharedMemory(create=True, size=count * MAX_FRAMES * 8)
    written = np.ndarray((count, MAX_FRAMES), dtype=np.float64, buffer=shm.buf)
    written[:] = np.nan
    mine, theirs = context.Pipe()
    stop = context.Event()
    process = context.Process(target=_farm_process, args=(count, shm.name, theirs, stop),
                              daemon=True)
    process.start()
    assert process.pid is not None
    handle = FarmHandle(mine.recv(), written, process.pid)
    try:
        yield handle
    finally:
        stop.set()
        if mine.poll(10.0):
            handle.frames_dropped = mine.recv()
        process.join(10.0)
        del written
        shm.close()
        shm.unlink()


# --- the server -----------------------------------------------------------------------------


@dataclass
class Server:
    base: str
    process: subprocess.Popen[bytes]

    @property
    def ws(self) -> str:
        return self.base.replace("http://", "ws://")

    def cpu_seconds(self) -> float:
        """User plus system CPU time so far of the server process and its live workers."""
        return _cpu_of({self.process.pid}, children=True)


def _cpu_of(pids: set[int], *, children: bool = False) -> float:
    """CPU seconds (user + system) of processes ``pids`` (and their children)."""
    total = 0
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(stat.parent.name) in pids or (children and int(fields[1]) in pids):
            total += int(fields[11]) + int(fields[12])
    return total / os.sysconf("SC_CLK_TCK")


def _free_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
        return port


@contextmanager
def server_process(env: dict[str, str]) -> Iterator[Server]:
    """``pdr serve`` on a free port and a temporary data folder, until the block ends."""
    with tempfile.TemporaryDirectory(prefix="pdr-bench-") as data:
        port = _free_port()
        full_env = {**os.environ, "PDR_OPERATOR_TOKEN": TOKEN, "PDR_SEED_BUNDLED": "false",
                    **env}
        process = subprocess.Popen(
            [sys.executable, "-m", "pdr.server.cli", "--port", str(port), "--data", data,
             "--log-level", "warning"], env=full_env, stdout=subprocess.DEVNULL)
        base = f"http://127.0.0.1:{port}"
        try:
            _wait_healthy(base, process)
            yield Server(base, process)
        finally:
            process.terminate()
            try:
                process.wait(15)
            except subprocess.TimeoutExpired:
                process.kill()


def _wait_healthy(base: str, process: subprocess.Popen[bytes]) -> None:
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError("the server exited at start")
        try:
            if httpx.get(f"{base}/api/health", timeout=1.0).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.1)
    raise RuntimeError("the server did not answer within 30 s")


# --- the viewers ----------------------------------------------------------------------------


@dataclass
class ViewerStats:
    messages: int = 0
    steps: int = 0
    dropped: int = 0
    frame_latency: list[float] = field(default_factory=list)
    server_latency: list[float] = field(default_factory=list)


async def view(url: str, farm: FarmHandle, rate_hz: float, stats: ViewerStats,
               measuring: asyncio.Event, stop: asyncio.Event) -> None:
    """Read the live stream; while ``measuring``, count and time the steps."""
    async with connect(url, max_size=None) as ws:
        while not stop.is_set():
            try:
                raw = await asyncio.wait_for(ws.recv(), 0.5)
            except TimeoutError:
                continue
            received = time.time()
            if not measuring.is_set():
                continue
            stats.messages += 1
            text = raw if isinstance(raw, str) else raw.decode()
            if '"type":"step"' in text:
                _time_step(json.loads(text), received, farm, rate_hz, stats)
            elif '"type":"stream"' in text:
                stats.dropped = max(stats.dropped, json.loads(text)["dropped"])


def _time_step(step: dict[str, Any], received: float, farm: FarmHandle, rate_hz: float,
               stats: ViewerStats) -> None:
    stats.steps += 1
    written = farm.written_at(int(step["handset"][1:]), round(step["t"] * rate_hz))
    if written is not None:
        stats.frame_latency.append(received - written)
    if step.get("received_at") is not None:
        stats.server_latency.append(received - step["received_at"])


# --- the run --------------------------------------------------------------------------------


async def _connect_all(server: Server, farm: FarmHandle, record: bool) -> int:
    """Connect every board (three tries each: an overloaded machine misses handshakes);
    returns how many failed."""
    limit = asyncio.Semaphore(4)
    async with httpx.AsyncClient(base_url=server.base, headers=AUTH, timeout=60) as http:
        async def one(index: int, path: str) -> bool:
            async with limit:
                for _ in range(3):
                    answer = await http.post("/api/devices", json={
                        "name": f"h{index:03d}", "port": path, "mounting": "flu",
                        "record": record})
                    if answer.status_code == 201:
                        return True
                print(f"h{index:03d} not connected: {answer.text}", file=sys.stderr)
                return False

        done = await asyncio.gather(*(one(i, path) for i, path in enumerate(farm.paths)))
    return done.count(False)


def _percentiles(values: list[float]) -> dict[str, float]:
    if not values:
        return {"p50_ms": math.nan, "p99_ms": math.nan, "max_ms": math.nan}
    array = np.asarray(values) * 1000.0
    return {"p50_ms": float(np.percentile(array, 50)), "p99_ms": float(np.percentile(array, 99)),
            "max_ms": float(array.max())}


async def run_live(handsets: int, viewers: int, seconds: float, warmup_s: float,
                   feed_interval_s: float, record: bool) -> dict[str, Any]:
    """The live load figures (see the module docstring)."""
    env = {"PDR_LIVE_FEED_INTERVAL_S": str(feed_interval_s)}
    figures: dict[str, Any] = {"handsets": handsets, "viewers": viewers, "rate_hz": 50,
                               "feed_interval_s": feed_interval_s, "recording": record}
    with farm_process(handsets) as farm, server_process(env) as server:
        started = time.perf_counter()
        figures["not_connected"] = await _connect_all(server, farm, record)
        figures["connect_all_s"] = round(time.perf_counter() - started, 2)
        stats = [ViewerStats() for _ in range(viewers)]
        measuring, stop = asyncio.Event(), asyncio.Event()
        tasks = [asyncio.create_task(view(f"{server.ws}/ws/live", farm, 50.0, s, measuring,
                                          stop)) for s in stats]
        await asyncio.sleep(warmup_s)
        cpu0, own0, t0 = server.cpu_seconds(), _own_cpu(), time.perf_counter()
        farm0 = farm.cpu_seconds()
        measuring.set()
        await asyncio.sleep(seconds)
        measuring.clear()
        elapsed = time.perf_counter() - t0
        cpu1, own1, farm1 = server.cpu_seconds(), _own_cpu(), farm.cpu_seconds()
        async with httpx.AsyncClient(base_url=server.base) as http:
            health = (await http.get("/api/health")).json()
        stop.set()
        results = await asyncio.gather(*tasks, return_exceptions=True)
    figures.update(_measured(stats, elapsed))
    figures.update({
        "frames_per_s": handsets * 50, "frames_dropped": farm.frames_dropped,
        "viewers_disconnected": health["disconnected"],
        "viewers_failed": sum(isinstance(r, BaseException) for r in results),
        "server_cpu_cores": (cpu1 - cpu0) / elapsed,
        "viewers_cpu_cores": (own1 - own0) / elapsed,
        "boards_cpu_cores": (farm1 - farm0) / elapsed, "machine_cpus": os.cpu_count()})
    return figures


def _measured(stats: list[ViewerStats], elapsed: float) -> dict[str, Any]:
    return {
        "seconds": round(elapsed, 2),
        "messages_per_s": sum(s.messages for s in stats) / elapsed,
        "steps_per_s": sum(s.steps for s in stats) / elapsed,
        "frame_to_ws_latency": _percentiles([v for s in stats for v in s.frame_latency]),
        "server_latency": _percentiles([v for s in stats for v in s.server_latency]),
        "messages_dropped": sum(s.dropped for s in stats)}


def _own_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


async def run_replay_hour() -> dict[str, Any]:
    """Replay one hour of 50 Hz 9-axis data as fast as possible to one WebSocket client."""
    from ..formats import write_pdr_csv

    with tempfile.TemporaryDirectory(prefix="pdr-bench-hour-") as folder:
        path = Path(folder) / "hour.csv"
        write_pdr_csv(walk(duration_s=3600.0, rate_hz=50.0, turn_rate_dps=2.0, noise=0.2,
                           seed=3).recording, path)
        with server_process({"PDR_SEED_BUNDLED": "true", "PDR_BUNDLED_RECORDINGS": folder,
                             "PDR_BUNDLED_MAPS": folder}) as server:
            rec_id = httpx.get(f"{server.base}/api/recordings").json()[0]["id"]
            messages = steps = 0
            async with connect(f"{server.ws}/ws/replay/{rec_id}?speed=0", max_size=None) as ws:
                await ws.recv()
                started = time.perf_counter()
                await ws.send(json.dumps({"type": "play"}))
                async for raw in ws:
                    messages += 1
                    text = raw if isinstance(raw, str) else raw.decode()
                    steps += '"type":"step"' in text
                    if '"state":"ended"' in text:
                        break
                elapsed = time.perf_counter() - started
    return {"recording_s": 3600.0, "seconds": round(elapsed, 3),
            "times_real_time": 3600.0 / elapsed, "messages": messages, "steps": steps}


def _print(figures: dict[str, Any]) -> None:
    for key, value in figures.items():
        if isinstance(value, dict):
            text = ", ".join(f"{k} {v:.1f}" if isinstance(v, float) else f"{k} {v}"
                             for k, v in value.items())
        elif isinstance(value, float):
            text = f"{value:,.2f}"
        else:
            text = str(value)
        print(f"{key:24s} {text}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pdr.server.bench",
                                     description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--handsets", type=int, default=200)
    parser.add_argument("--viewers", type=int, default=20)
    parser.add_argument("--seconds", type=float, default=20.0, help="measuring time")
    parser.add_argument("--warmup", type=float, default=5.0, help="seconds before measuring")
    parser.add_argument("--feed-interval", type=float, default=0.02,
                        help="PDR_LIVE_FEED_INTERVAL_S of the server")
    parser.add_argument("--no-record", action="store_true", help="handsets not recorded")
    parser.add_argument("--replay-hour", action="store_true",
                        help="measure a one-hour replay as fast as possible instead")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if args.replay_hour:
        figures = asyncio.run(run_replay_hour())
    else:
        figures = asyncio.run(run_live(args.handsets, args.viewers, args.seconds, args.warmup,
                                       args.feed_interval, not args.no_record))
    if args.json:
        print(json.dumps(figures))
    else:
        _print(figures)
    return 0


if __name__ == "__main__":
    sys.exit(main())
