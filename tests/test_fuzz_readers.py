"""Property-based fuzzing of every reader (the short, in-suite counterpart of ``make fuzz``):
the seed corpus, then random and mutated inputs. A reader must return or raise a
`ParetoswarmError`; any other exception fails the test."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).parent / "fuzz"))

from harness import READERS, Workspace, corpus, run_one  # noqa: E402


@pytest.fixture(scope="module")
def ws():
    space = Workspace()
    yield space
    space.close()


@pytest.mark.parametrize("reader", sorted(READERS))
def test_the_seed_corpus_passes(ws, reader):
    files = corpus(reader)
    assert files, f"no seed corpus for {reader}"
    for path in files:
        run_one(ws, reader, path.read_bytes())


@st.composite
def mutated(draw, reader: str):
    """A corpus file with a few byte edits (insert, delete, replace), or random bytes."""
    if draw(st.booleans()):
        return draw(st.binary(max_size=300))
    data = bytearray(draw(st.sampled_from(corpus(reader))).read_bytes())
    for _ in range(draw(st.integers(1, 6))):
        at = draw(st.integers(0, len(data)))
        kind = draw(st.sampled_from(["insert", "delete", "replace"]))
        chunk = draw(
            st.sampled_from(
                [
                    b"0",
                    b"1",
                    b"-1",
                    b"\n",
                    b" ",
                    b",",
                    b"\t",
                    b"nan",
                    b"1e999",
                    b"[",
                    b"{",
                    b"\xff",
                    b"99999999",
                    b"+",
                    b"\xc2\xb2",
                    b"1" * 30,
                ]
            )
        )
        if kind == "insert":
            data[at:at] = chunk
        elif kind == "delete":
            del data[at : at + len(chunk)]
        else:
            data[at : at + len(chunk)] = chunk
    return bytes(data)


@pytest.mark.parametrize("reader", sorted(READERS))
def test_random_inputs_give_a_clear_error_or_a_result(ws, reader):
    @settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
    @given(mutated(reader))
    def check(data):
        run_one(ws, reader, data)

    check()
