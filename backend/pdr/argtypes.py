"""Argument types of the command line: numbers within bounds, refused by argparse with a
message saying what was expected (never NaN, never a traceback)."""

from __future__ import annotations

import argparse
from collections.abc import Callable


def number(low: float, high: float) -> Callable[[str], float]:
    """A number from ``low`` to ``high``."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not low <= value <= high:  # false for NaN
            raise argparse.ArgumentTypeError(f"expected a number from {low:g} to {high:g}, "
                                             f"got {text!r}")
        return value
    return parse


def whole_number(low: int, high: int, what: str = "a whole number") -> Callable[[str], int]:
    """A whole number from ``low`` to ``high``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected {what} from {low} to {high}, "
                                             f"got {text!r}")
        return value
    return parse


#: Bounds of a position (m) and of a time on a recording's clock (s; some formats keep the
#: Unix time): the server's, beyond which distances to the track overflow.
MAX_METRES = 1e6
MAX_SECONDS = 1e10


def point(text: str) -> tuple[float, float]:
    """``X,Y`` in metres."""
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y in metres, got {text!r}") from None
    if not _within(x, MAX_METRES) or not _within(y, MAX_METRES):
        raise argparse.ArgumentTypeError(f"expected X,Y in metres from {-MAX_METRES:g} to "
                                         f"{MAX_METRES:g}, got {text!r}")
    return x, y


def fix(text: str) -> tuple[float, float, float]:
    """``T,X,Y``: a known position (metres) at a time (s, the recording's clock)."""
    try:
        t, x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected T,X,Y (seconds, metres), got {text!r}") \
            from None
    if not (_within(t, MAX_SECONDS) and _within(x, MAX_METRES) and _within(y, MAX_METRES)):
        raise argparse.ArgumentTypeError(
            f"expected T,X,Y (seconds from {-MAX_SECONDS:g} to {MAX_SECONDS:g}, metres from "
            f"{-MAX_METRES:g} to {MAX_METRES:g}), got {text!r}")
    return t, x, y


def _within(value: float, bound: float) -> bool:
    """Whether ``value`` lies in ``[-bound, bound]`` (never for NaN)."""
    return -bound <= value <= bound
