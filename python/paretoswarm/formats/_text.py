"""Shared helpers of the text readers: reading a file with clear errors."""

from __future__ import annotations

from pathlib import Path

from ..errors import FormatError


def read_lines(path: str | Path) -> list[str]:
    """The file's lines without line endings (``\\r\\n`` or ``\\n``)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise FormatError(path, None, f"not a UTF-8 text file ({e.reason} at byte {e.start})") from None
    except OSError as e:
        raise FormatError(path, None, f"cannot read the file ({e.strerror})") from None
    return text.splitlines()


def parse_int(path, line_no: int, token: str, what: str) -> int:
    try:
        return int(token)
    except ValueError:
        raise FormatError(path, line_no, f"{what} must be an integer, got {token!r}") from None


def parse_float(path, line_no: int, token: str, what: str) -> float:
    try:
        return float(token)
    except ValueError:
        raise FormatError(path, line_no, f"{what} must be a number, got {token!r}") from None
