"""Incremental parser of the board's byte stream into frames (formats §1).

The protocol has no start byte and no checksum, and a USB serial line delivers frames split
across reads, several in one read, garbage, and a truncated frame at unplug. So the parser
resynchronises on its own: at each position it accepts a frame only if its header is
plausible for the parser's role:

* host role (reading a board): control ``0x40`` data with id ``0x52`` and, when the output
  mode is known, exactly its length (else any possible data length); ``0x80`` ACK and
  ``0x41`` trace with a known id, ACKs of fixed size with that size; ``0xC0`` NACK with a
  known id and length 2;
* device role (the emulator reading a host): ``0x20`` commands with a known id and its
  payload size, or an unknown id (to be NACKed);

and no frame is longer than a 64-byte USB packet. A complete candidate followed by bytes
that cannot start a frame is checked once more: when a plausible frame starts inside it and
the stream continues sensibly from there, the candidate was a truncated frame and its bytes
are discarded. Bytes that start no frame are discarded one by one and counted. When the
line has been idle, :meth:`FrameParser.drain` discards a held partial "frame" (nothing is
in transit, so it was garbage claiming a length).

Data frames carry a 16-bit sample counter (the first frame after start carries 1; it wraps
from 65535 to 0): each data frame gets ``lost_before``, the number of frames the counter
skipped. A counter that jumps back to 1 is a new acquisition, not a loss.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from .data import DataLayout, payload_sizes
from .protocol import (
    ACK_PAYLOAD,
    COMMAND_PAYLOAD,
    KNOWN_IDS,
    MAX_FRAME_SIZE,
    Control,
    Frame,
    MessageId,
)

Role = Literal["host", "device"]
_DATA, _TRACE, _ACK, _NACK, _COMMAND = (int(Control.DATA), int(Control.TRACE),
                                        int(Control.ACK), int(Control.NACK),
                                        int(Control.COMMAND))
_DATA_ID = int(MessageId.START_ACQUISITION)
_MAX_LENGTH = MAX_FRAME_SIZE - 2
_ANY_DATA_LENGTHS = frozenset(size + 1 for size in payload_sizes())
_ACK_LENGTHS = {int(k): v + 1 for k, v in ACK_PAYLOAD.items()}
_CONTROLS: dict[Role, frozenset[int]] = {
    "host": frozenset((_DATA, _TRACE, _ACK, _NACK)),
    "device": frozenset((_COMMAND,)),
}
#: A line quiet for this long has nothing in transit (see :meth:`FrameParser.drain`).
IDLE_S = 0.05


@dataclass
class ParserStats:
    """What the parser has seen since it was made (or since :meth:`FrameParser.reset`)."""

    bytes_in: int = 0
    frames: int = 0
    data_frames: int = 0
    discarded_bytes: int = 0
    truncated_frames: int = 0
    lost_frames: int = 0
    restarts: int = 0
    by_control: dict[int, int] = field(default_factory=dict)


class FrameParser:
    """``feed(bytes) -> list[Frame]``, keeping what is left of a partial frame for later."""

    def __init__(self, role: Role = "host", layout: DataLayout | None = None) -> None:
        self.role: Role = role
        self._controls = _CONTROLS[role]
        self._buffer = bytearray()
        self._data_length: int | None = None
        self._last_counter: int | None = None
        self.stats = ParserStats()
        self.set_layout(layout)

    def set_layout(self, layout: DataLayout | None) -> None:
        """The data payload layout to expect (from the output mode), or None for any."""
        self._data_length = None if layout is None else layout.length_byte

    def new_acquisition(self) -> None:
        """Start/stop resets the board's counter: forget the last one seen."""
        self._last_counter = None

    @property
    def pending(self) -> int:
        """Bytes held back as the start of an incomplete frame."""
        return len(self._buffer)

    def feed(self, data: bytes) -> list[Frame]:
        """Parse ``data`` (with what was left from before); return the complete frames."""
        self.stats.bytes_in += len(data)
        buf = self._buffer
        buf += data
        frames: list[Frame] = []
        pos = self._scan(buf, frames)
        del buf[:pos]
        return frames

    def drain(self) -> list[Frame]:
        """The line has been idle: nothing is in transit, so held bytes that do not form a
        frame are garbage (say ``0x20`` followed by a large length). Drop them byte by
        byte, returning any frames found behind them."""
        frames: list[Frame] = []
        buf = self._buffer
        while buf:
            del buf[0]
            self.stats.discarded_bytes += 1
            del buf[:self._scan(buf, frames)]
        return frames

    def close(self) -> int:
        """End of stream (port closed or unplugged): the held bytes are a truncated frame.
        Returns how many bytes were dropped."""
        dropped = len(self._buffer)
        if dropped:
            self.stats.discarded_bytes += dropped
            self.stats.truncated_frames += 1
        self._buffer.clear()
        return dropped

    def reset(self) -> None:
        """Forget everything held (for a new port); statistics are kept."""
        self.close()
        self._last_counter = None

    # --- scanning ---------------------------------------------------------------------

    def _scan(self, buf: bytearray, frames: list[Frame]) -> int:
        """Accept frames from the start of ``buf``; return the position to keep from."""
        n = len(buf)
        pos = 0
        data_length = self._data_length
        controls = self._controls
        stats = self.stats
        while n - pos >= 3:
            control, length = buf[pos], buf[pos + 1]
            # fast path: a data frame of the expected length followed by a frame start
            if control == _DATA and length == data_length and buf[pos + 2] == _DATA_ID:
                end = pos + length + 2
                if end > n:
                    break
                if end == n or buf[end] in controls or \
                        (inner := self._inner_start(buf, pos, end)) is None:
                    frames.append(self._data(bytes(buf[pos + 3:end])))
                    pos = end
                    continue
                pos = self._skip_truncated(pos, inner)
                continue
            if not self._plausible(control, length, buf[pos + 2]):
                pos += 1
                stats.discarded_bytes += 1
                continue
            end = pos + length + 2
            if end > n:
                break
            if end < n and buf[end] not in controls and \
                    (inner := self._inner_start(buf, pos, end)) is not None:
                pos = self._skip_truncated(pos, inner)
                continue
            frames.append(self._frame(control, buf[pos + 2], bytes(buf[pos + 3:end])))
            pos = end
        return pos

    def _plausible(self, control: int, length: int, msg_id: int) -> bool:
        """Whether ``control, length, id`` can start a frame for this role (formats §1)."""
        if control not in self._controls or length < 1 or length > _MAX_LENGTH:
            return False
        if control == _COMMAND:
            if msg_id not in KNOWN_IDS:
                return True  # to be NACKed "unsupported"
            size = COMMAND_PAYLOAD.get(msg_id, 0)
            return length - 1 >= 3 if size is None else length - 1 == size
        if control == _DATA:
            expected = self._data_length
            return msg_id == _DATA_ID and (length == expected if expected is not None
                                           else length in _ANY_DATA_LENGTHS)
        if msg_id not in KNOWN_IDS:
            return False
        if control == _NACK:
            return length == 2
        if control == _ACK:
            return _ACK_LENGTHS.get(msg_id, length) == length
        return True  # trace

    def _starts_frame(self, buf: bytearray, pos: int) -> bool:
        """A plausible header at ``pos`` (or too few bytes left to tell)."""
        if len(buf) - pos < 3:
            return buf[pos] in self._controls
        return self._plausible(buf[pos], buf[pos + 1], buf[pos + 2])

    def _inner_start(self, buf: bytearray, pos: int, end: int) -> int | None:
        """The first position inside ``pos+1..end-1`` where a plausible frame starts and
        ends exactly at the buffer's end or before another plausible start."""
        for inner in range(pos + 1, end):
            if not self._starts_frame(buf, inner):
                continue
            if len(buf) - inner < 3:
                return inner
            stop = inner + buf[inner + 1] + 2
            if stop == len(buf) or (stop < len(buf) and self._starts_frame(buf, stop)):
                return inner
        return None

    def _skip_truncated(self, pos: int, inner: int) -> int:
        """The candidate at ``pos`` is a truncated frame: discard it up to ``inner``."""
        self.stats.discarded_bytes += inner - pos
        self.stats.truncated_frames += 1
        return inner

    # --- frames -----------------------------------------------------------------------

    def _frame(self, control: int, msg_id: int, payload: bytes) -> Frame:
        if control == _DATA:
            return self._data(payload)
        stats = self.stats
        stats.frames += 1
        stats.by_control[control] = stats.by_control.get(control, 0) + 1
        return Frame(control, msg_id, payload)

    def _data(self, payload: bytes) -> Frame:
        """A data frame, with the frames its counter says were lost before it."""
        stats = self.stats
        stats.frames += 1
        stats.data_frames += 1
        counter = (payload[0] << 8) | payload[1] if len(payload) >= 2 else None
        last = self._last_counter
        lost = 0
        if counter is not None:
            if last is not None:
                gap = (counter - last - 1) & 0xFFFF
                if counter == 1 and last != 0 and gap:
                    stats.restarts += 1
                elif gap != 0xFFFF:  # 0xFFFF: the same counter again, not a loss
                    lost = gap
                    stats.lost_frames += gap
            self._last_counter = counter
        return Frame(_DATA, _DATA_ID, payload, lost)
