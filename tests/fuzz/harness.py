"""One function per reader that feeds it raw bytes, shared by the property tests
(``tests/test_fuzz_readers.py``) and the long coverage-guided run (``make fuzz``,
``fuzz_readers.py`` with atheris).

A reader passes an input when it returns or raises a `ParetoswarmError` (one clear line for
the user). Anything else — another exception, a RecursionError, a MemoryError — is a
failure; hangs and unbounded allocations are caught by the fuzzer's time and memory limits.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
CORPUS = Path(__file__).resolve().parent / "corpus"


class Workspace:
    """A scratch folder (in RAM when /dev/shm exists) holding the fixture maps, so that
    readers that need a map or a world find one, and each input is written to a file."""

    def __init__(self) -> None:
        base = "/dev/shm" if os.path.isdir("/dev/shm") else None
        self.dir = Path(tempfile.mkdtemp(prefix="paretoswarm-fuzz-", dir=base))
        for name in ("tiny.map", "tiny-movingai.map", "tiny.3dmap"):
            shutil.copy(FIXTURES / name, self.dir / name)
        from paretoswarm.formats import read_3dmap, read_movingai_map, read_thesis_map

        self.movingai = read_movingai_map(self.dir / "tiny-movingai.map")
        self.voxel = read_3dmap(self.dir / "tiny.3dmap")
        self.thesis = read_thesis_map(self.dir / "tiny.map")

    def file(self, name: str, data: bytes) -> Path:
        path = self.dir / name
        path.write_bytes(data)
        return path

    def close(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)


def _thesis_map(ws: Workspace, data: bytes) -> None:
    from paretoswarm.formats import read_thesis_map

    read_thesis_map(ws.file("in.map", data))


def _movingai_map(ws: Workspace, data: bytes) -> None:
    from paretoswarm.formats import read_movingai_map

    read_movingai_map(ws.file("in.map", data))


def _movingai_scen(ws: Workspace, data: bytes) -> None:
    from paretoswarm.formats import read_movingai_scen

    read_movingai_scen(ws.file("in.scen", data), ws.movingai)


def _voxel_map(ws: Workspace, data: bytes) -> None:
    from paretoswarm.formats import read_3dmap

    read_3dmap(ws.file("in.3dmap", data))


def _voxel_scen(ws: Workspace, data: bytes) -> None:
    from paretoswarm.formats import read_3dscen

    read_3dscen(ws.file("in.3dscen", data), ws.voxel)


def _any_map(ws: Workspace, data: bytes) -> None:
    from paretoswarm.formats import load_map

    load_map(ws.file("any.map", data))


def _scenario(ws: Workspace, data: bytes) -> None:
    from paretoswarm.formats import load_scenario

    load_scenario(ws.file("in.yaml", data))


def _plan(ws: Workspace, data: bytes) -> None:
    from paretoswarm.plan import Plan
    from paretoswarm.validate import validate_plan

    plan = Plan.load(ws.file("in.json", data))
    validate_plan(plan, ws.thesis.blocked)


def _front(ws: Workspace, data: bytes) -> None:
    from paretoswarm.front import Front

    front = Front.load(ws.file("front.json", data))
    front.grid_disagreement()


READERS = {
    "thesis_map": _thesis_map,
    "movingai_map": _movingai_map,
    "movingai_scen": _movingai_scen,
    "voxel_map": _voxel_map,
    "voxel_scen": _voxel_scen,
    "any_map": _any_map,
    "scenario": _scenario,
    "plan": _plan,
    "front": _front,
}


def run_one(ws: Workspace, reader: str, data: bytes) -> None:
    """Feed ``data`` to ``reader``; raises only on a failure (not a `ParetoswarmError`)."""
    from paretoswarm.errors import ParetoswarmError

    try:
        READERS[reader](ws, data)
    except ParetoswarmError:
        pass


def corpus(reader: str) -> list[Path]:
    return sorted(p for p in (CORPUS / reader).iterdir() if p.is_file())
