"""The project's own error types: everything a user can cause ends in one of these."""

from __future__ import annotations


class PdrError(Exception):
    """Base class of every error the project raises on purpose, with a readable message."""


class FormatError(PdrError):
    """A recording could not be read; says where (line, column) when it knows."""

    def __init__(self, message: str, *, path: str | None = None, line: int | None = None,
                 column: int | None = None) -> None:
        # a quoted piece of a binary file must not put control bytes on a terminal
        self.reason = _printable(message)
        self.path = path
        self.line = line
        self.column = column
        super().__init__(self._render())

    def _render(self) -> str:
        where = []
        if self.path:
            where.append(self.path)
        if self.line is not None:
            where.append(f"line {self.line}")
        if self.column is not None:
            where.append(f"column {self.column}")
        return f"{', '.join(where)}: {self.reason}" if where else self.reason


def _printable(text: str) -> str:
    """``text`` with control characters (other than tab and newline) written as escapes."""
    return "".join(c if c.isprintable() or c in "\t\n" else repr(c)[1:-1] for c in text)


class SettingsError(PdrError):
    """Settings that name an unknown key or hold a value outside its allowed range."""


class PipelineError(PdrError):
    """The pipeline cannot run on the given input (for example no accelerometer)."""
