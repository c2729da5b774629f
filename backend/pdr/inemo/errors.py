"""Errors of the iNEMO layer; all are :class:`~pdr.errors.PdrError` with a readable message."""

from __future__ import annotations

from ..errors import PdrError


class ProtocolError(PdrError):
    """Bytes or values that do not follow the frame protocol (formats §1)."""


class DeviceError(PdrError):
    """A device session could not do what was asked (port, answer, state)."""


class NackError(DeviceError):
    """The board answered a command with a NACK (formats §1: NACK error codes)."""

    def __init__(self, command: str, code: int, meaning: str) -> None:
        self.command = command
        self.code = code
        super().__init__(f"the board refused {command}: {meaning} (NACK code {code})")


class DeviceTimeout(DeviceError):
    """The board did not answer a command in time."""


class PortLost(DeviceError):
    """The serial port vanished (unplugged) and was not back in time."""


class EmulatorError(PdrError):
    """The emulator could not be set up (no pseudo-terminal, bad recording, link path)."""
