"""Throughput of the frame parser (``python -m pdr.inemo.bench``): MB/s of data frames.

The stream is default-mode data frames (27 bytes, formats §1) at 100 Hz with a little
garbage and one ACK every 1000 frames, fed in reads of 64 to 4096 bytes as a USB serial
line delivers them. The issue asks for at least 5 MB/s on one core; a 100 Hz board sends
about 2.7 kB/s.
"""

from __future__ import annotations

import argparse
import random
import time
from typing import Any

from .data import SensorSample, layout
from .output_mode import ALL_SENSORS
from .parser import FrameParser
from .protocol import MessageId, ack, data_frame

TARGET_MB_PER_S = 5.0


def make_stream(frames: int = 100_000, seed: int = 0) -> bytes:
    """``frames`` data frames with a sample counter, occasional ACKs and garbage bytes."""
    rng = random.Random(seed)
    codec = layout(ALL_SENSORS)
    parts = []
    for i in range(frames):
        sample = SensorSample(counter=(i + 1) & 0xFFFF, acc=(12, -30, 1002), gyro=(1, -2, 0),
                              mag=(170, 5, -480), pressure=10132, temperature=251)
        parts.append(data_frame(codec.encode(sample)).encode())
        if i % 1000 == 999:
            parts.append(ack(MessageId.GET_OUTPUT_MODE, b"\x1f\x18\x00\x00").encode())
            parts.append(bytes(rng.randrange(1, 16) for _ in range(3)))
    return b"".join(parts)


def chunks(stream: bytes, seed: int = 1) -> list[bytes]:
    """The stream cut into reads of 64 to 4096 bytes."""
    rng = random.Random(seed)
    out, pos = [], 0
    while pos < len(stream):
        size = rng.randrange(64, 4097)
        out.append(stream[pos:pos + size])
        pos += size
    return out


def run(frames: int = 200_000, repeats: int = 3) -> dict[str, Any]:
    """Parse the stream ``repeats`` times; the best time gives the throughput."""
    stream = make_stream(frames)
    reads = chunks(stream)
    best = float("inf")
    parsed = 0
    for _ in range(repeats):
        parser = FrameParser(layout=layout(ALL_SENSORS))
        started = time.perf_counter()
        parsed = sum(len(parser.feed(chunk)) for chunk in reads)
        best = min(best, time.perf_counter() - started)
    mb_per_s = len(stream) / best / 1e6
    return {"bytes": len(stream), "frames": parsed, "seconds": best,
            "mb_per_s": mb_per_s, "frames_per_s": parsed / best,
            "boards_at_100hz": mb_per_s * 1e6 / 2700.0, "target_mb_per_s": TARGET_MB_PER_S}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pdr.inemo.bench", description=__doc__)
    parser.add_argument("--frames", type=int, default=200_000)
    args = parser.parse_args(argv)
    figures = run(args.frames)
    print(f"frame parser: {figures['mb_per_s']:.1f} MB/s "
          f"({figures['frames_per_s']:,.0f} frames/s, {figures['bytes']:,} bytes in "
          f"{figures['seconds']:.3f} s; enough for {figures['boards_at_100hz']:,.0f} boards "
          f"at 100 Hz; target {TARGET_MB_PER_S:g} MB/s)")
    return 0 if figures["mb_per_s"] >= TARGET_MB_PER_S else 1


if __name__ == "__main__":
    raise SystemExit(main())
