"""Shared helpers of the text readers: reading a file with clear errors and a size bound."""

from __future__ import annotations

import math
import os
import re
import stat
from pathlib import Path

from ..errors import FormatError
from ..limits import MAX_MAP_BYTES
from ..names import describe_token


def read_bytes(path: str | Path, limit: int, what: str = "file", head: int | None = None) -> bytes:
    """The whole content (or, with ``head``, the first ``head`` bytes) of a regular file of
    at most ``limit`` bytes. Anything else (a folder, ``/dev/zero``, a pipe, a bigger file)
    is refused before it is read."""
    try:
        with open(path, "rb") as f:
            info = os.fstat(f.fileno())
            if not stat.S_ISREG(info.st_mode):
                raise FormatError(path, None, f"cannot read the {what}: not a regular file")
            if info.st_size > limit:
                raise FormatError(path, None, f"the {what} is {_mb(info.st_size)}, more than the limit of {_mb(limit)}")
            if head is not None:
                return f.read(head)
            data = read_at_most(f, info.st_size, limit)
    except IsADirectoryError:
        raise FormatError(path, None, f"cannot read the {what}: it is a folder") from None
    except OSError as e:
        raise FormatError(path, None, f"cannot read the {what} ({e.strerror or e})") from None
    if len(data) > limit:
        raise FormatError(path, None, f"the {what} is more than the limit of {_mb(limit)}")
    return data


def read_at_most(f, size: int, limit: int, data: bytes = b"") -> bytes:
    """The rest of the open file ``f`` (``size`` bytes by fstat, ``data`` already read), and
    if it grew meanwhile up to ``limit`` + 1 bytes: a buffer of the file's size, not of the
    limit's (a read of ``limit`` + 1 bytes allocates that much at once)."""
    want = min(size, limit) + 1 - len(data)
    data += f.read(max(want, 0))
    if len(data) > size and len(data) <= limit:  # it grew while it was read
        data += f.read(limit + 1 - len(data))
    return data


def read_text(path: str | Path, limit: int, what: str = "file") -> str:
    """`read_bytes` decoded as UTF-8, with a clear error for any other encoding."""
    data = read_bytes(path, limit, what)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise FormatError(path, None, f"not a UTF-8 text file ({e.reason} at byte {e.start})") from None


def read_lines(path: str | Path, limit: int = MAX_MAP_BYTES, what: str = "file") -> list[str]:
    """The file's lines without line endings (``\\r\\n`` or ``\\n``)."""
    return read_text(path, limit, what).splitlines()


def stream_lines(path: str | Path, limit: int, what: str = "file"):
    """The file's lines without line endings, one at a time, as (line number, text): a
    reader that needs only the first rows of a large file (``--agents 1`` of a 60 MB
    ``.scen``) stops there instead of reading and splitting it all. The same checks as
    `read_bytes` (a regular file of at most ``limit`` bytes, refused before it is read) and
    `read_text` (UTF-8, the line named)."""
    try:
        f = open(path, "rb")  # noqa: SIM115 - closed by the generator's finally
    except IsADirectoryError:
        raise FormatError(path, None, f"cannot read the {what}: it is a folder") from None
    except OSError as e:
        raise FormatError(path, None, f"cannot read the {what} ({e.strerror or e})") from None
    try:
        info = os.fstat(f.fileno())
        if not stat.S_ISREG(info.st_mode):
            raise FormatError(path, None, f"cannot read the {what}: not a regular file")
        if info.st_size > limit:
            raise FormatError(path, None, f"the {what} is {_mb(info.st_size)}, more than the limit of {_mb(limit)}")
        total = 0
        for line_no, raw in enumerate(_raw_lines(f, path, what), start=1):
            total += len(raw)
            if total > limit:  # it grew while it was read
                raise FormatError(path, None, f"the {what} is more than the limit of {_mb(limit)}")
            try:
                text = raw.decode("utf-8")
            except UnicodeDecodeError as e:
                raise FormatError(path, line_no, f"not a UTF-8 text file ({e.reason} at byte {e.start})") from None
            yield line_no, text.rstrip("\n").removesuffix("\r")
    finally:
        f.close()


def _raw_lines(f, path, what: str):
    try:
        yield from f
    except OSError as e:
        raise FormatError(path, None, f"cannot read the {what} ({e.strerror or e})") from None


def _mb(n: int) -> str:
    return f"{n / (1 << 20):.1f} MB" if n >= 1 << 20 else f"{n} bytes"


_INTEGER = re.compile(r"[+-]?[0-9]{1,18}")


def parse_int(path, line_no: int, token: str, what: str) -> int:
    """An ASCII decimal integer of at most 18 digits (so no huge or exotic numbers)."""
    if not _INTEGER.fullmatch(token):
        raise FormatError(path, line_no, f"{what} must be an integer, got {describe_token(token)}")
    return int(token)


def parse_float(path, line_no: int, token: str, what: str) -> float:
    try:
        value = float(token)
    except ValueError:
        raise FormatError(path, line_no, f"{what} must be a number, got {describe_token(token)}") from None
    if not math.isfinite(value):
        raise FormatError(path, line_no, f"{what} must be a finite number, got {describe_token(token)}")
    return value


#: The versions MovingAI's scenario files (.scen, .3dscen) carry: its benchmarks say
#: ``version 1`` (some older 2D sets ``version 1.0``); any other is a format we do not know.
SCENARIO_VERSIONS = ("1", "1.0")


def check_scenario_version(path, first_line: str | None) -> None:
    """Refuse a MovingAI scenario whose first line is not ``version 1`` (or ``1.0``)."""
    first = first_line.split() if first_line is not None else []
    if first[:1] != ["version"]:
        raise FormatError(path, 1, "expected a 'version 1' first line")
    if len(first) != 2:
        found = "no version" if len(first) == 1 else f"{len(first) - 1} values after 'version'"
        raise FormatError(path, 1, f"the version line holds {found} (MovingAI's files say 'version 1')")
    if first[1] not in SCENARIO_VERSIONS:
        found = describe_token(first[1])
        raise FormatError(
            path, 1, f"scenario version {found} is not one paretoswarm reads (MovingAI's files say 'version 1')"
        )
