"""Shared fixtures: our own small files under fixtures/, and the benchmark maps and
scenarios the repository carries under data/ (source and licence in data/README.md)."""

from __future__ import annotations

from pathlib import Path

import pytest

FIXTURES = Path(__file__).parent / "fixtures"
DATA = Path(__file__).parent / "data"


def data_file(*parts: str) -> Path:
    """A file under tests/data. It is part of the repository, so a missing one is an
    error (a broken checkout), not a reason to skip."""
    path = DATA.joinpath(*parts)
    if not path.exists():
        raise FileNotFoundError(f"test data missing from the checkout: {path}")
    return path


@pytest.fixture
def fixtures() -> Path:
    return FIXTURES
