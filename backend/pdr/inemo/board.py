"""An emulated iNEMO V2 board: the protocol state machine of formats §1, fed by a recording.

:class:`EmulatedBoard` answers host commands and produces data frames in real time; it does
no I/O (the pseudo-terminal is :mod:`.emulator`), and takes the time as an argument, so it
can be tested without waiting.

Behaviour (formats §1): before Connect every command but Connect is NACKed with 5 (not
connected); unknown ids are NACKed with 1 (unsupported), a wrong payload size with 4 (wrong
syntax), values out of range with 2; Enter DFU mode is NACKed with 3 (not executable).
Set output mode checks ``S`` (reserved bit 6 clear), ``F`` (rate codes 0-6, output type 0)
and stores ``N``; AHRS on forces 50 Hz, which Get output mode reports. Start acquisition
resets the counter (the first frame carries 1); with ``N`` > 0 the board stops after ``N``
frames. Reset board ACKs and returns to the disconnected state.

Data: frame ``k`` (from 0) is the recording at ``t0 + k / rate`` (the last sample at or
before that time), quantised to board units (calibrated: mg, dps, mGauss, 0.1 mbar,
0.1 °C; raw: the sensitivities of :mod:`.units`); the magnetometer is held between its
30 Hz updates (formats §1: sensor defaults). Pressure and temperature, which a Recording
does not hold, are constant (1013.25 hPa, 25 °C). At the end of the recording the board
stops sending, or with ``loop`` starts over (the counter goes on).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..samples import FloatArray, Recording
from . import protocol as p
from .data import Ahrs, SensorSample, layout_of
from .errors import EmulatorError, ProtocolError
from .output_mode import OutputMode, Sensor
from .units import PRESSURE_DECI_MBAR, TEMPERATURE_DECI_C, scales

IntArray = NDArray[np.int64]
MAG_RATE_HZ = 30.0
PRESSURE_PA = 101325.0
TEMPERATURE_C = 25.0
#: The constant pressure and temperature in board units.
_PRESSURE_COUNTS = round(float(PRESSURE_DECI_MBAR.from_si(PRESSURE_PA)))
_TEMPERATURE_COUNTS = round(float(TEMPERATURE_DECI_C.from_si(TEMPERATURE_C)))
#: At most this many seconds of frames are sent at once after a stall.
MAX_BURST_S = 10.0


@dataclass(frozen=True)
class BoardIdentity:
    """What the emulated board reports (formats §1: versions, MCU id, libraries)."""

    firmware: str = "iNEMO V2 emulator (firmware 2.2 protocol)"
    hardware: str = "STEVAL-MKI062V2 (emulated)"
    mcu_id: bytes = bytes(range(0x10, 0x1C))
    libraries: p.Library = p.Library.AHRS | p.Library.COMPASS | p.Library.TRACE


@dataclass
class BoardState:
    """The emulated board's state, for diagnostics and tests."""

    connected: bool = False
    acquiring: bool = False
    mode: OutputMode = field(default_factory=OutputMode)
    trace: bool = False
    led: bool = False
    parameters: dict[tuple[int, int], bytes] = field(default_factory=dict)
    sent: int = 0  # data frames produced in this acquisition
    started_at: float = 0.0


class _Quantised:
    """The recording in board units, per mode, with the sample to use at each time."""

    def __init__(self, recording: Recording) -> None:
        if len(recording) < 1:
            raise EmulatorError("the recording has no samples to emulate")
        self.t = recording.t - recording.t[0]
        self.period = 1.0 / recording.sample_rate_hz if len(recording) > 1 else 0.02
        self.duration = float(self.t[-1]) + self.period
        self._si = {"acc": recording.acc, "gyro": recording.gyro, "mag": recording.mag}
        self._cache: dict[tuple[str, bool], IntArray] = {}

    def counts(self, name: str, raw: bool) -> IntArray | None:
        """The sensor in board units (rounded, clipped to s16), or None when absent."""
        key = (name, raw)
        if key not in self._cache:
            si = self._si[name]
            if si is None:
                return None
            values = np.rint(scales(raw)[name].from_si(np.nan_to_num(si)))
            self._cache[key] = np.clip(values, -0x8000, 0x7FFF).astype(np.int64)
        return self._cache[key]

    def index_at(self, seconds: float) -> int:
        """The last sample at or before ``seconds`` from the start."""
        return max(int(np.searchsorted(self.t, seconds + 1e-9, side="right")) - 1, 0)


class EmulatedBoard:
    """The board: :meth:`handle` answers a command frame, :meth:`due` yields data frames."""

    def __init__(self, recording: Recording, *, loop: bool = False,
                 identity: BoardIdentity | None = None, hold_mag: bool = True) -> None:
        self.recording = recording
        self.loop = loop
        self.identity = identity or BoardIdentity()
        self.hold_mag = hold_mag
        self.state = BoardState()
        self._data = _Quantised(recording)
        self.finished = False  # the recording ran out (without loop)

    # --- commands -------------------------------------------------------------------------

    def handle(self, frame: p.Frame, now: float) -> list[p.Frame]:
        """The answer to one host command frame (formats §1)."""
        msg_id = frame.msg_id
        if msg_id not in p.KNOWN_IDS:
            return [p.nack(msg_id, p.NackCode.UNSUPPORTED)]
        expected = p.COMMAND_PAYLOAD.get(msg_id, 0)
        if (expected is None and len(frame.payload) < 3) or \
                (expected is not None and len(frame.payload) != expected):
            return [p.nack(msg_id, p.NackCode.WRONG_SYNTAX)]
        if msg_id == p.MessageId.CONNECT:
            self.state.connected = True
            return [p.ack(msg_id)]
        if not self.state.connected:
            return [p.nack(msg_id, p.NackCode.NOT_CONNECTED)]
        return self._connected(frame, now)

    def _connected(self, frame: p.Frame, now: float) -> list[p.Frame]:
        m, payload, s = p.MessageId(frame.msg_id), frame.payload, self.state
        ident = self.identity
        if m in (p.MessageId.DISCONNECT, p.MessageId.RESET_BOARD):
            self.state = BoardState(mode=s.mode if m == p.MessageId.DISCONNECT else OutputMode())
            return [p.ack(m)]
        if m == p.MessageId.ENTER_DFU:
            return [p.nack(m, p.NackCode.NOT_EXECUTABLE)]
        if m in (p.MessageId.TRACE, p.MessageId.LED):
            if payload[0] > 1:
                return [p.nack(m, p.NackCode.OUT_OF_RANGE)]
            setattr(s, "trace" if m == p.MessageId.TRACE else "led", bool(payload[0]))
            return [p.ack(m)]
        answers: dict[p.MessageId, bytes] = {
            p.MessageId.GET_DEVICE_MODE: bytes((1 if s.acquiring else 0,)),
            p.MessageId.GET_MCU_ID: ident.mcu_id,
            p.MessageId.GET_FIRMWARE_VERSION: ident.firmware.encode("ascii"),
            p.MessageId.GET_HARDWARE_VERSION: ident.hardware.encode("ascii"),
            p.MessageId.IDENTIFY: b"",
            p.MessageId.GET_AHRS_LIBRARY: bytes((int(p.Library.AHRS in ident.libraries),)),
            p.MessageId.GET_LIBRARIES: bytes((int(ident.libraries),)),
            p.MessageId.GET_OUTPUT_MODE: self._reported_mode().encode(),
        }
        if m in answers:
            return [p.ack(m, answers[m])]
        if m in (p.MessageId.SET_SENSOR_PARAMETER, p.MessageId.GET_SENSOR_PARAMETER,
                 p.MessageId.RESTORE_DEFAULT_PARAMETER):
            return [self._parameter(m, payload)]
        if m == p.MessageId.SET_OUTPUT_MODE:
            return [self._set_mode(payload)]
        if m == p.MessageId.START_ACQUISITION:
            return self._start(now)
        s.acquiring = False  # STOP_ACQUISITION
        return [p.ack(m)]

    def _reported_mode(self) -> OutputMode:
        mode = self.state.mode
        return OutputMode(mode.sensors, mode.raw, mode.ahrs, mode.effective_rate_hz,
                          mode.samples)

    def _parameter(self, m: p.MessageId, payload: bytes) -> p.Frame:
        sensor, parameter = payload[0], payload[1]
        if sensor > max(p.SensorId):
            return p.nack(m, p.NackCode.OUT_OF_RANGE)
        key = (sensor, parameter)
        if m == p.MessageId.SET_SENSOR_PARAMETER:
            self.state.parameters[key] = bytes(payload[2:])
            return p.ack(m)
        if m == p.MessageId.RESTORE_DEFAULT_PARAMETER:
            self.state.parameters.pop(key, None)
            return p.ack(m)
        return p.ack(m, bytes((sensor, parameter)) + self.state.parameters.get(key, b"\x00"))

    def _set_mode(self, payload: bytes) -> p.Frame:
        if self.state.acquiring:
            return p.nack(p.MessageId.SET_OUTPUT_MODE, p.NackCode.NOT_EXECUTABLE)
        try:
            self.state.mode = OutputMode.decode(payload)
        except ProtocolError:
            return p.nack(p.MessageId.SET_OUTPUT_MODE, p.NackCode.OUT_OF_RANGE)
        return p.ack(p.MessageId.SET_OUTPUT_MODE)

    def _start(self, now: float) -> list[p.Frame]:
        s = self.state
        s.acquiring, s.sent, s.started_at = True, 0, now
        self.finished = False
        answer = [p.ack(p.MessageId.START_ACQUISITION)]
        if s.trace:
            answer.append(p.trace_frame(f"acquisition started: {s.mode.describe()}"))
        return answer

    # --- data -----------------------------------------------------------------------------

    def due(self, now: float) -> list[bytes]:
        """The encoded data frames whose time has come by ``now`` (frame k is sent at
        ``start + (k + 1) / rate``)."""
        s = self.state
        if not (s.acquiring and s.connected):
            return []
        rate = s.mode.effective_rate_hz
        target = math.floor((now - s.started_at) * rate + 1e-9)
        target = min(target, s.sent + int(MAX_BURST_S * rate))
        if s.mode.samples:
            target = min(target, s.mode.samples)
        codec = layout_of(s.mode)
        out = []
        while s.sent < target:
            sample = self.sample(s.sent)
            if sample is None:
                s.acquiring, self.finished = False, True
                break
            out.append(p.data_frame(codec.encode(sample)).encode())
            s.sent += 1
        if s.mode.samples and s.sent >= s.mode.samples:
            s.acquiring = False
        return out

    def sample(self, k: int) -> SensorSample | None:
        """Frame ``k`` (from 0) of the current acquisition, or None past the end."""
        mode = self.state.mode
        seconds = k / mode.effective_rate_hz
        if self.loop:
            seconds = math.fmod(seconds, self._data.duration)
        elif seconds >= self._data.duration:
            return None
        i = self._data.index_at(seconds)
        out: dict[str, object] = {"counter": (k + 1) & 0xFFFF}
        for name, bit, hold_hz in (("acc", Sensor.ACC, None), ("gyro", Sensor.GYRO, None),
                                   ("mag", Sensor.MAG, MAG_RATE_HZ if self.hold_mag else None)):
            if bit in mode.sensors:
                out[name] = self._vector(name, mode.raw, i if hold_hz is None else
                                         self._data.index_at(math.floor(seconds * hold_hz)
                                                             / hold_hz))
        if Sensor.PRESSURE in mode.sensors:
            out["pressure"] = _PRESSURE_COUNTS
        if Sensor.TEMPERATURE in mode.sensors:
            out["temperature"] = _TEMPERATURE_COUNTS
        if mode.ahrs:
            out["ahrs"] = self._ahrs(i)
        return SensorSample(**out)  # type: ignore[arg-type]

    def _vector(self, name: str, raw: bool, i: int) -> tuple[int, int, int]:
        counts = self._data.counts(name, raw)
        if counts is None:  # the recording lacks this sensor: the board sends zeros
            return (0, 0, 0)
        return (int(counts[i, 0]), int(counts[i, 1]), int(counts[i, 2]))

    def _ahrs(self, i: int) -> Ahrs:
        """Roll and pitch from gravity, yaw from the levelled field; quaternion (ZYX)."""
        rec = self.recording
        acc = rec.acc[i]
        roll = math.atan2(acc[1], acc[2])
        pitch = math.atan2(-acc[0], math.hypot(acc[1], acc[2]))
        yaw = 0.0
        if rec.mag is not None:
            mx, my, mz = (float(v) for v in rec.mag[i])
            xh = mx * math.cos(pitch) + (my * math.sin(roll) + mz * math.cos(roll)) * \
                math.sin(pitch)
            yh = my * math.cos(roll) - mz * math.sin(roll)
            yaw = math.atan2(-yh, xh)
        return Ahrs(math.degrees(roll), math.degrees(pitch), math.degrees(yaw),
                    _quaternion(roll, pitch, yaw))


def _quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def expected_counts(recording: Recording, name: str, raw: bool = False) -> FloatArray:
    """A sensor of ``recording`` in board units as the emulator sends it (for tests)."""
    counts = _Quantised(recording).counts(name, raw)
    if counts is None:
        raise EmulatorError(f"the recording has no {name}")
    return counts.astype(np.float64)
