"""Argument types of the command line: numbers within bounds, refused by argparse with a
message saying what was expected (never NaN, never a traceback)."""

from __future__ import annotations

import argparse
import math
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


def point(text: str) -> tuple[float, float]:
    """``X,Y`` in metres."""
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y in metres, got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise argparse.ArgumentTypeError(f"expected X,Y in metres, got {text!r}")
    return x, y


def fix(text: str) -> tuple[float, float, float]:
    """``T,X,Y``: a known position (metres) at a time (s, the recording's clock)."""
    try:
        t, x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected T,X,Y (seconds, metres), got {text!r}") \
            from None
    if not all(math.isfinite(v) for v in (t, x, y)):
        raise argparse.ArgumentTypeError(f"expected T,X,Y (seconds, metres), got {text!r}")
    return t, x, y
