"""Hardening leftovers: inputs read only as far as a command needs them, option bounds on
every command, and the messages of errors raised once planning started."""

from __future__ import annotations

from pathlib import Path

import pytest
from paretoswarm import cli
from paretoswarm.errors import FormatError
from paretoswarm.formats import read_3dscen, read_movingai_map, read_movingai_scen, scenario_from_movingai

DATA = Path(__file__).parent / "data" / "movingai"


def run_cli(capsys, *args) -> tuple[int, str, str]:
    """The command line in this process: (exit code, stdout, stderr)."""
    with pytest.raises(SystemExit) as done:
        cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    code = done.value.code
    return (0 if code is None else code), out, err


def one_line(err: str) -> bool:
    return "Traceback" not in err and len(err.strip().splitlines()) == 1


# --- a scenario file is read only as far as the agents asked for ----------------------------


def _scen_with_garbage_after(tmp_path: Path, good_rows: int) -> Path:
    rows = (DATA / "random-32-32-20-random-1.scen").read_text().splitlines()
    path = tmp_path / "random-32-32-20-random-1.scen"
    path.write_text("\n".join(rows[: 1 + good_rows] + ["not a query at all"] * 3) + "\n")
    return path


def test_a_scen_is_read_only_up_to_the_queries_asked(tmp_path):
    world = read_movingai_map(DATA / "random-32-32-20.map")
    path = _scen_with_garbage_after(tmp_path, 2)
    assert [r.line for r in read_movingai_scen(path, world, queries=2)] == [2, 3]
    with pytest.raises(FormatError, match=r":4: expected 9 tab-separated fields"):
        read_movingai_scen(path, world)
    sc = scenario_from_movingai(DATA / "random-32-32-20.map", path, 1)
    assert len(sc.robots) == 1
    with pytest.raises(FormatError, match=r":4:"):
        scenario_from_movingai(DATA / "random-32-32-20.map", path, 3)


def test_a_3dscen_is_read_only_up_to_the_queries_asked(tmp_path):
    path = tmp_path / "Simple.3dmap.3dscen"
    path.write_text("version 1\nSimple.3dmap\n0 0 0 1 1 1 2 1\n1 1 1 0 0 0 2 1\nbroken\n")
    assert len(read_3dscen(path, queries=2)[1]) == 2
    with pytest.raises(FormatError, match=r":5: expected 8 values"):
        read_3dscen(path)


def test_a_scen_that_is_not_utf8_names_its_line(tmp_path):
    path = tmp_path / "a.scen"
    path.write_bytes(b"version 1\n\xff\xfe\n")
    with pytest.raises(FormatError, match=r"a.scen:2: not a UTF-8 text file"):
        read_movingai_scen(path)
