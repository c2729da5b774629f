"""The iNEMO V2 serial frame protocol: frames, commands and responses (formats §1).

A frame is ``[control][length][message id][payload...]``; ``length`` = payload bytes + 1
(it counts the id byte), so the whole frame is ``length + 2`` bytes. There is no start
byte and no checksum. Control byte values in use: host command ``0x20``, sensor data
``0x40``, trace ``0x41``, ACK ``0x80``, NACK ``0xC0`` (bits 7-6 the frame type, ``0x20``
"ACK required", ``0x10`` "more fragments", bits 1-0 QoS).

Examples from UM1017 (formats §1): connect ``20 01 00``, its ACK ``80 01 00``, a NACK
``C0 02 00 <err>``.

Where the document is silent this module assumes, and says so in the docstrings: a frame
fits one 64-byte USB full-speed packet (the firmware expects one command per packet),
trace frames carry the Trace id ``0x07`` and ASCII text, a sensor parameter value is one or
more bytes, and version strings are ASCII.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import NamedTuple

from .errors import ProtocolError
from .output_mode import OutputMode


class Control(enum.IntEnum):
    """Control byte values in use (formats §1)."""

    COMMAND = 0x20
    DATA = 0x40
    TRACE = 0x41
    ACK = 0x80
    NACK = 0xC0


class MessageId(enum.IntEnum):
    """Message ids (formats §1, the command table)."""

    CONNECT = 0x00
    DISCONNECT = 0x01
    RESET_BOARD = 0x02
    ENTER_DFU = 0x03
    TRACE = 0x07
    LED = 0x08
    GET_DEVICE_MODE = 0x10
    GET_MCU_ID = 0x12
    GET_FIRMWARE_VERSION = 0x13
    GET_HARDWARE_VERSION = 0x14
    IDENTIFY = 0x15
    GET_AHRS_LIBRARY = 0x17
    GET_LIBRARIES = 0x18
    SET_SENSOR_PARAMETER = 0x20
    GET_SENSOR_PARAMETER = 0x21
    RESTORE_DEFAULT_PARAMETER = 0x22
    SET_OUTPUT_MODE = 0x50
    GET_OUTPUT_MODE = 0x51
    START_ACQUISITION = 0x52
    STOP_ACQUISITION = 0x53


class NackCode(enum.IntEnum):
    """NACK error codes (formats §1). Before Connect every command is NACKed with 5."""

    UNSUPPORTED = 1
    OUT_OF_RANGE = 2
    NOT_EXECUTABLE = 3
    WRONG_SYNTAX = 4
    NOT_CONNECTED = 5


NACK_MEANINGS: dict[int, str] = {
    NackCode.UNSUPPORTED: "command not supported",
    NackCode.OUT_OF_RANGE: "value out of range",
    NackCode.NOT_EXECUTABLE: "command not executable now",
    NackCode.WRONG_SYNTAX: "wrong syntax",
    NackCode.NOT_CONNECTED: "not connected (send Connect first)",
}


class SensorId(enum.IntEnum):
    """Sensor numbers of the sensor parameter commands (formats §1)."""

    ACC = 0
    MAG = 1
    GYRO_PITCH_ROLL = 2
    GYRO_YAW = 3
    PRESSURE = 4
    TEMPERATURE = 5


class Library(enum.IntFlag):
    """Bits of the Get libraries answer (formats §1)."""

    AHRS = 0x01
    COMPASS = 0x02
    ALTIMETER = 0x04
    TRACE = 0x08
    FAT = 0x10


#: Assumption: a frame fits one 64-byte USB full-speed packet.
MAX_FRAME_SIZE = 64
MAX_PAYLOAD = MAX_FRAME_SIZE - 3
HEADER_SIZE = 3
KNOWN_IDS = frozenset(int(m) for m in MessageId)

#: Payload size of each host command; None = variable (formats §1 command table).
COMMAND_PAYLOAD: dict[int, int | None] = {
    MessageId.TRACE: 1, MessageId.LED: 1, MessageId.SET_SENSOR_PARAMETER: None,
    MessageId.GET_SENSOR_PARAMETER: 2, MessageId.RESTORE_DEFAULT_PARAMETER: 2,
    MessageId.SET_OUTPUT_MODE: 4,
}
#: Payload size of each ACK where the document fixes it; others are variable.
ACK_PAYLOAD: dict[int, int] = {
    MessageId.CONNECT: 0, MessageId.DISCONNECT: 0, MessageId.SET_OUTPUT_MODE: 0,
    MessageId.GET_OUTPUT_MODE: 4, MessageId.GET_MCU_ID: 12,
    MessageId.START_ACQUISITION: 0, MessageId.STOP_ACQUISITION: 0,
}


class Frame(NamedTuple):
    """One frame. ``lost_before`` is set by the parser on data frames: how many data frames
    the sample counter says were lost just before this one."""

    control: int
    msg_id: int
    payload: bytes = b""
    lost_before: int = 0

    def encode(self) -> bytes:
        """The frame's bytes: ``control, payload + 1, id, payload`` (formats §1)."""
        if len(self.payload) > 0xFE:
            raise ProtocolError(f"a payload of {len(self.payload)} bytes does not fit a frame")
        return bytes((self.control, len(self.payload) + 1, self.msg_id)) + self.payload

    @property
    def name(self) -> str:
        """The message id's name, e.g. ``SET_OUTPUT_MODE`` (or its hex value)."""
        return message_name(self.msg_id)


def message_name(msg_id: int) -> str:
    """``MessageId`` name of ``msg_id``, or ``0x..`` when unknown."""
    try:
        return MessageId(msg_id).name
    except ValueError:
        return f"{msg_id:#04x}"


def command_label(msg_id: int) -> str:
    """A command for messages: ``Set output mode (0x50)``."""
    name = message_name(msg_id)
    return f"{name.replace('_', ' ').capitalize()} ({msg_id:#04x})"


# --- host commands (formats §1 command table) -------------------------------------------

def command(msg_id: int, payload: bytes = b"") -> Frame:
    """A host command frame, control ``0x20``."""
    return Frame(Control.COMMAND, msg_id, bytes(payload))


def connect() -> Frame:
    return command(MessageId.CONNECT)


def disconnect() -> Frame:
    return command(MessageId.DISCONNECT)


def reset_board() -> Frame:
    return command(MessageId.RESET_BOARD)


def enter_dfu() -> Frame:
    return command(MessageId.ENTER_DFU)


def trace(on: bool) -> Frame:
    """Trace on/off (1 byte)."""
    return command(MessageId.TRACE, bytes((int(on),)))


def led(on: bool) -> Frame:
    """LED on/off (1 byte)."""
    return command(MessageId.LED, bytes((int(on),)))


def get_device_mode() -> Frame:
    return command(MessageId.GET_DEVICE_MODE)


def get_mcu_id() -> Frame:
    return command(MessageId.GET_MCU_ID)


def get_firmware_version() -> Frame:
    return command(MessageId.GET_FIRMWARE_VERSION)


def get_hardware_version() -> Frame:
    return command(MessageId.GET_HARDWARE_VERSION)


def identify() -> Frame:
    return command(MessageId.IDENTIFY)


def get_ahrs_library() -> Frame:
    return command(MessageId.GET_AHRS_LIBRARY)


def get_libraries() -> Frame:
    return command(MessageId.GET_LIBRARIES)


def set_sensor_parameter(sensor: SensorId, parameter: int, value: bytes) -> Frame:
    """Set sensor parameter: sensor, parameter, value (assumed one or more bytes)."""
    if not value:
        raise ProtocolError("a sensor parameter value needs at least one byte")
    return command(MessageId.SET_SENSOR_PARAMETER,
                   bytes((_byte("sensor", sensor), _byte("parameter", parameter))) + value)


def get_sensor_parameter(sensor: SensorId, parameter: int) -> Frame:
    return command(MessageId.GET_SENSOR_PARAMETER,
                   bytes((_byte("sensor", sensor), _byte("parameter", parameter))))


def restore_default_parameter(sensor: SensorId, parameter: int) -> Frame:
    return command(MessageId.RESTORE_DEFAULT_PARAMETER,
                   bytes((_byte("sensor", sensor), _byte("parameter", parameter))))


def set_output_mode(mode: OutputMode) -> Frame:
    """``20 05 50 S F Nh Nl``."""
    return command(MessageId.SET_OUTPUT_MODE, mode.encode())


def get_output_mode() -> Frame:
    return command(MessageId.GET_OUTPUT_MODE)


def start_acquisition() -> Frame:
    return command(MessageId.START_ACQUISITION)


def stop_acquisition() -> Frame:
    return command(MessageId.STOP_ACQUISITION)


# --- responses ----------------------------------------------------------------------------

def ack(msg_id: int, payload: bytes = b"") -> Frame:
    """An ACK, control ``0x80``, e.g. ``80 01 00`` for Connect."""
    return Frame(Control.ACK, msg_id, bytes(payload))


def nack(msg_id: int, code: int) -> Frame:
    """A NACK ``C0 02 <id> <err>``."""
    return Frame(Control.NACK, msg_id, bytes((_byte("error code", code),)))


def trace_frame(text: str) -> Frame:
    """A trace frame, control ``0x41`` (assumed: id ``0x07`` and ASCII text)."""
    data = text.encode("ascii", errors="replace")[:MAX_PAYLOAD]
    return Frame(Control.TRACE, MessageId.TRACE, data)


def data_frame(payload: bytes) -> Frame:
    """A sensor data frame ``40 LL 52`` + payload."""
    return Frame(Control.DATA, MessageId.START_ACQUISITION, payload)


@dataclass(frozen=True)
class SensorParameter:
    """A sensor parameter answer: sensor, parameter, value bytes."""

    sensor: int
    parameter: int
    value: bytes


def nack_code(frame: Frame) -> int:
    """The error code of a NACK (formats §1: ``C0 02 <id> <err>``)."""
    if frame.control != Control.NACK or len(frame.payload) != 1:
        raise ProtocolError(f"not a NACK: control {frame.control:#04x}, "
                            f"{len(frame.payload)} payload bytes")
    return frame.payload[0]


def nack_meaning(code: int) -> str:
    return NACK_MEANINGS.get(code, f"unknown error code {code}")


def decode_string(payload: bytes) -> str:
    """A version string answer (ASCII assumed; trailing NULs and spaces removed)."""
    return payload.rstrip(b"\x00").decode("ascii", errors="replace").strip()


def decode_mcu_id(payload: bytes) -> str:
    """The 12-byte MCU id as 24 hex digits."""
    if len(payload) != 12:
        raise ProtocolError(f"an MCU id is 12 bytes, not {len(payload)}")
    return payload.hex()


def decode_libraries(payload: bytes) -> Library:
    """The libraries bitmask (1 AHRS, 2 compass, 4 altimeter, 8 trace, 0x10 FAT)."""
    if len(payload) != 1:
        raise ProtocolError(f"the libraries answer is 1 byte, not {len(payload)}")
    return Library(payload[0] & 0x1F)


def decode_flag(payload: bytes) -> int:
    """A one-byte answer (device mode, AHRS library)."""
    if len(payload) != 1:
        raise ProtocolError(f"expected a one-byte answer, got {len(payload)} bytes")
    return payload[0]


def decode_sensor_parameter(payload: bytes) -> SensorParameter:
    """A Get sensor parameter answer: sensor, parameter, value."""
    if len(payload) < 3:
        raise ProtocolError(f"a sensor parameter answer is at least 3 bytes, not {len(payload)}")
    return SensorParameter(payload[0], payload[1], bytes(payload[2:]))


def _byte(name: str, value: int) -> int:
    if not 0 <= int(value) <= 0xFF:
        raise ProtocolError(f"{name} must be 0-255, not {value}")
    return int(value)
