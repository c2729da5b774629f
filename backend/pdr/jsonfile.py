"""Reading a JSON file a user gave (settings, a map, a person, a ground truth), with one
message for each way it can be unreadable."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .errors import PdrError


class JsonFileError(PdrError):
    """A JSON file could not be read; the message says why, without the path."""


def read_json(path: str | Path, what: str) -> Any:
    """The JSON value in the file at ``path`` (``what`` it holds names it in a message):
    JsonFileError when it cannot be read or decoded, is not JSON (line and column), holds an
    integer too long to convert, is nested too deeply, or gives a key twice in one object
    (which JSON parsers settle differently: Python's keeps the last)."""
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"),
                          object_pairs_hook=_without_repeated_keys)
    except FileNotFoundError:
        raise JsonFileError(f"no such file (of {what})") from None
    except IsADirectoryError:
        raise JsonFileError(f"a folder, not a file of {what}") from None
    except OSError as error:
        raise JsonFileError(f"cannot read {what}: {error.strerror or error}") from None
    except UnicodeDecodeError as error:
        raise JsonFileError(f"cannot read {what}: {error}") from None
    except json.JSONDecodeError as error:
        raise JsonFileError(f"not JSON: {error.msg} at line {error.lineno}, "
                            f"column {error.colno}") from None
    except ValueError as error:  # an integer too long to convert
        raise JsonFileError(f"not JSON: {error}") from None
    except RecursionError:
        raise JsonFileError("the JSON is nested too deeply") from None


def _without_repeated_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """An object's pairs as a dict; JsonFileError when a key is given twice."""
    found: dict[str, Any] = {}
    for key, value in pairs:
        if key in found:
            raise JsonFileError(f"the key {key!r} is given twice in one object; which one is "
                                "meant?")
        found[key] = value
    return found
