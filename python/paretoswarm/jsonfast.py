"""Reading large JSON documents fast, with the standard library's results and messages.

Two costs dominate reading a plan of a million cells: the cyclic garbage collector, which
runs again and again while a parser creates a million small lists (JSON cannot hold a
cycle, so there is nothing for it to find: `collector_paused` turns it off meanwhile), and
the standard library's parser itself (msgspec reads the same bytes in half the time:
`loads_exact`; orjson, measured too, gained little, and it reads integers beyond 64 bits as
floats).

msgspec is used only where it reads a document exactly as ``json.loads`` does: it refuses
what is not strict JSON (NaN and Infinity, which the plan reader names by field, a
byte-order mark, lone surrogates, numbers beyond a double, invalid UTF-8, deep nesting),
and then ``loads_exact`` answers `NOT_READ` and the caller reads the document with the
standard library, which gives its own result or its own message (with the line).
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager

#: What `loads_exact` answers for a document the standard library must read.
NOT_READ = object()


@contextmanager
def collector_paused() -> Iterator[None]:
    """The cyclic garbage collector off inside the block (back on after, if it was on).
    Reference counting still frees everything that is dropped; only cycles wait."""
    was_on = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_on:
            gc.enable()


def loads_exact(data: bytes):
    """``data`` parsed by msgspec, or `NOT_READ` where msgspec would not read it as
    ``json.loads`` does (module text): then the caller parses it with the standard library."""
    import msgspec

    try:
        with collector_paused():
            return msgspec.json.decode(data)
    except (msgspec.DecodeError, RecursionError):
        return NOT_READ
