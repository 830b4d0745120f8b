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


#: Robot names that would break a page that pasted them into its HTML or its scripts.
HOSTILE_NAMES = ("</script><b>x", 'R&D "1"', "cf3")


def uneven_doughnut(folder: Path):
    """Three drones on the seed's doughnut map at different distances from its hole, named
    `HOSTILE_NAMES`: a front of two points with different makespans (18 and 19)."""
    import yaml
    from paretoswarm.examples import example_path
    from paretoswarm.formats import load_scenario

    starts_goals = (([1, 1, 0], [7, 11, 2]), ([4, 4, 1], [1, 11, 2]), ([7, 1, 2], [4, 8, 1]))
    robots = [{"name": n, "start": s, "goal": g} for n, (s, g) in zip(HOSTILE_NAMES, starts_goals, strict=True)]
    path = Path(folder) / "uneven.yaml"
    scenario = {"map": str(example_path("doughnut.map")), "fleet": {"model": "cell"}, "robots": robots}
    path.write_text(yaml.safe_dump(scenario))
    return load_scenario(path)
