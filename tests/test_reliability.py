"""Reliability and security: names never become paths unsanitized, reads are bounded,
writes are atomic, an interrupt keeps the best plan, output locations follow one rule,
every bad input is one clear line, and the validator rejects every corruption of a plan."""

from __future__ import annotations

import errno
import hashlib
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cli_run import one_line, run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from paretoswarm import cli
from paretoswarm.errors import OutputError
from paretoswarm.fleet import Body, Fleet
from paretoswarm.names import name_problem
from paretoswarm.output import atomic_path, atomic_write, file_names, inside, safe_filename
from paretoswarm.plan import Plan

FIXTURES = Path(__file__).parent / "fixtures"

# A 6 x 5 seed map (ring of walls, 4 x 3 free cells inside) and three robots on rows y = 1..3.
OPEN_MAP = "1,1,1,1,1,1\n1,0,0,0,0,1\n1,0,0,0,0,1\n1,0,0,0,0,1\n1,1,1,1,1,1\n"
OTHER_MAP = "1,1,1,1,1,1\n1,0,0,0,0,1\n1,0,0,0,0,1\n1,0,0,0,0,1\n1,1,1,1,1,1\n".replace(
    "1,0,0,0,0,1\n1,1,1,1,1,1", "1,0,0,0,1,1\n1,1,1,1,1,1"
)


def _robot(name, cells):
    cells = [list(c) + [0] for c in cells]
    arrival = max((t + 1 for t, c in enumerate(cells) if c != cells[-1]), default=0)
    return {
        "name": name,
        "start": cells[0],
        "goal": cells[-1],
        "path": [c for k, c in enumerate(cells) if k == 0 or c != cells[k - 1]],
        "path_index": 0,
        "schedule": cells,
        "arrival": arrival,
    }


def base_plan() -> dict:
    """A valid plan/2 document on OPEN_MAP (makespan 3, sum of costs 9)."""
    robots = [
        _robot("a", [(1, 1), (2, 1), (3, 1), (4, 1)]),
        _robot("b", [(1, 3), (2, 3), (3, 3), (4, 3)]),
        _robot("c", [(4, 2), (3, 2), (2, 2), (1, 2)]),
    ]
    return {
        "format": "paretoswarm.plan/2",
        "map": "open.map",
        "cell_size": [1.0, 1.0, 1.0],
        "origin": [0.0, 0.0, 0.0],
        "collision": "cell",
        "makespan": 3,
        "sum_of_costs": 9,
        "lower_bound": 3,
        "lower_bound_sum": 9,
        "lower_bound_makespan": 3,
        "map_sha256": hashlib.sha256(OPEN_MAP.encode()).hexdigest(),
        "solver": {"name": "exact", "paths_per_robot": 4},
        "robots": robots,
    }


def write_plan(folder: Path, data, name="p.json", map_text=OPEN_MAP) -> Path:
    (folder / "open.map").write_text(map_text)
    path = folder / name
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


# --- the validator: the base plan is valid, every corruption is rejected (exit 1) -----------


def test_the_base_plan_is_valid(tmp_path, capsys):
    code, out, err = run_cli(capsys, "validate", write_plan(tmp_path, base_plan()))
    assert code == 0 and "valid (3 robots, makespan 3)" in out, err


def test_a_plan_1_file_still_loads_and_validates(tmp_path, capsys):
    data = base_plan()
    data["format"] = "paretoswarm.plan/1"
    for key in ("lower_bound_sum", "lower_bound_makespan", "map_sha256"):
        del data[key]
    assert run_cli(capsys, "validate", write_plan(tmp_path, data))[0] == 0


def test_a_schedule_that_revisits_cells_without_a_path_is_valid(tmp_path, capsys):
    data = base_plan()
    # robot a steps down and back up before leaving (a MAPF plan steps aside like this)
    data["robots"][0] = _robot("a", [(1, 1), (1, 2), (1, 1), (2, 1), (3, 1), (4, 1)])
    del data["robots"][0]["path"], data["robots"][0]["path_index"]
    data["robots"][2] = _robot("c", [(4, 2), (4, 2), (4, 2), (3, 2), (2, 2), (2, 2)])
    for r in data["robots"][1:]:
        r["schedule"] += [r["schedule"][-1]] * (6 - len(r["schedule"]))
    data.update(makespan=5, sum_of_costs=5 + 3 + 4, lower_bound=5, lower_bound_sum=3 + 3 + 2, lower_bound_makespan=3)
    code, _, err = run_cli(capsys, "validate", write_plan(tmp_path, data))
    assert code == 0, err


def _set(path, value):
    def change(d):
        target = d
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value

    return change


def _drop(path):
    def change(d):
        target = d
        for key in path[:-1]:
            target = target[key]
        del target[path[-1]]

    return change


def _robots(*robots, **fields):
    def change(d):
        d["robots"] = [_robot(name, cells) for name, cells in robots]
        for k in ("lower_bound_sum", "lower_bound_makespan"):
            d.pop(k)
        d.update(fields)

    return change


def _append_wait(d):
    for r in d["robots"]:
        r["schedule"].append(r["schedule"][-1])
    d["makespan"] = 4


CORRUPTIONS = {
    "duplicated name": (_set(("robots", 1, "name"), "a"), "used twice"),
    "envelope intrusion": (
        lambda d: d.update(collision="envelope", envelope=[1.2, 1.2]),
        "come inside the envelope",
    ),
    "unknown collision": (_set(("collision",), "ghost"), "unknown collision model"),
    "unknown objective": (_set(("objective",), "speed"), "unknown objective"),
    "negative cell size": (_set(("cell_size",), [-1.0, 1.0, 1.0]), "cell_size[0] must be positive"),
    "zero cell size": (_set(("cell_size",), [1.0, 0, 1.0]), "cell_size[1] must be positive"),
    "path index beyond the candidates": (_set(("robots", 0, "path_index"), 7), "beyond the 4 candidate paths"),
    "NaN cell size": (lambda d: d.update(cell_size=["__NaN__", 1, 1]), "must be a finite number, got nan"),
    "infinite cell size": (lambda d: d.update(cell_size=["__INF__", 1, 1]), "must be a finite number, got inf"),
    "NaN in a free-form field": (lambda d: d["solver"].update(time_s="__NaN__"), "NaN"),
    "jump of two cells": (_set(("robots", 0, "schedule", 1), [3, 1, 0]), "not a wait or a step"),
    "diagonal step": (_set(("robots", 0, "schedule", 1), [2, 2, 0]), "not a wait or a step"),
    "through a wall": (_set(("robots", 0, "schedule", 1), [1, 0, 0]), "inside an obstacle"),
    "out of the map": (_set(("robots", 0, "schedule", 1), [1, -1, 0]), "outside the map"),
    "wrong start": (_set(("robots", 0, "start"), [2, 2, 0]), "not at its start"),
    "not ending at the goal": (_set(("robots", 0, "goal"), [4, 2, 0]), "does not end at its goal"),
    "wrong arrival": (_set(("robots", 0, "arrival"), 2), "reported arrival 2"),
    "negative arrival": (_set(("robots", 0, "arrival"), -1), "arrival must be at least 0"),
    "makespan beyond the last arrival": (_append_wait, "makespan 4 is not the last arrival 3"),
    "schedule of the wrong length": (
        lambda d: d["robots"][0]["schedule"].append([4, 1, 0]),
        "schedule has 5 steps, expected makespan + 1 = 4",
    ),
    "wrong sum of costs": (_set(("sum_of_costs",), 8), "sum_of_costs 8 is not the sum of arrivals 9"),
    "wrong seed lower bound": (_set(("lower_bound",), 2), "lower_bound 2 is not the longest chosen path 3"),
    "lower bound above the cost": (_set(("lower_bound_sum",), 10), "lower_bound_sum 10 exceeds"),
    "wrong lower bound": (_set(("lower_bound_makespan",), 2), "lower_bound_makespan 2 is not the longest"),
    "vertex conflict": (
        _robots(
            ("a", [(1, 1), (2, 1), (3, 1), (4, 1)]),
            ("c", [(3, 2), (3, 1), (3, 1), (3, 1)]),
            makespan=3,
            sum_of_costs=4,
        ),
        "'a' and 'c' are both in (3, 1, 0)",
    ),
    "swap conflict": (
        _robots(("x", [(2, 2), (3, 2)]), ("y", [(3, 2), (2, 2)]), makespan=1, sum_of_costs=2, lower_bound=1),
        "swap cells",
    ),
    "following conflict under strict": (
        _robots(
            ("x", [(2, 2), (3, 2)]),
            ("y", [(3, 2), (4, 2)]),
            makespan=1,
            sum_of_costs=2,
            lower_bound=1,
            collision="strict",
        ),
        "while 'x' leaves it (strict)" if False else "leaves it (strict)",
    ),
    "path cells not neighbours": (_set(("robots", 0, "path"), [[1, 1, 0], [3, 1, 0], [4, 1, 0]]), "not neighbours"),
    "path without its index": (_drop(("robots", 0, "path_index")), "path and path_index come together"),
    "missing schedule": (_drop(("robots", 0, "schedule")), "missing field 'schedule'"),
    "coordinate as a string": (_set(("robots", 0, "start"), ["1", 1, 0]), "3 integers"),
    "coordinate as true": (_set(("robots", 0, "goal"), [True, 1, 0]), "3 integers"),
    "coordinate beyond any map": (_set(("robots", 0, "schedule", 1), [10**30, 1, 0]), "beyond any map"),
    "two-coordinate cell": (_set(("robots", 0, "schedule", 0), [1, 1]), "3 integers"),
    "envelope plan without its envelope": (_set(("collision",), "envelope"), "needs its envelope"),
    "robots not a list": (_set(("robots",), {"a": 1}), "robots must be a list"),
    "cell size of two numbers": (_set(("cell_size",), [1, 1]), "list of 3 numbers"),
    "interrupted not a boolean": (_set(("interrupted",), "yes"), "true or false"),
    "name with a control character": (_set(("robots", 0, "name"), "a\nb"), "control character"),
}


@pytest.mark.parametrize("name", sorted(CORRUPTIONS))
def test_a_corrupted_plan_is_rejected_with_exit_1_and_its_reason(tmp_path, capsys, name):
    change, words = CORRUPTIONS[name]
    data = base_plan()
    change(data)
    text = json.dumps(data).replace('"__NaN__"', "NaN").replace('"__INF__"', "1e999")
    code, _, err = run_cli(capsys, "validate", write_plan(tmp_path, text))
    assert code == 1 and words in err and one_line(err), err


def test_a_swapped_map_of_the_same_size_is_rejected(tmp_path, capsys):
    code, _, err = run_cli(capsys, "validate", write_plan(tmp_path, base_plan(), map_text=OTHER_MAP))
    assert code == 1 and "the map is not the plan's" in err and one_line(err)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("[" * 100_000 + "]" * 100_000, "a JSON object"),
        (b'{"format": "paretoswarm.plan/2", "map": "caf\xe9"}', "not a UTF-8 text file"),
    ],
)
def test_plan_files_that_are_not_plans_are_one_line(tmp_path, capsys, text, words):
    path = tmp_path / "p.json"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    code, _, err = run_cli(capsys, "validate", path)
    assert code in (1, 2) and words in err and one_line(err), err


def test_relative_map_paths_resolve_against_the_plan_folder(tmp_path, capsys, monkeypatch):
    folder = tmp_path / "project" / "plans"
    folder.mkdir(parents=True)
    (tmp_path / "project" / "maps").mkdir()
    (tmp_path / "project" / "maps" / "open.map").write_text(OPEN_MAP)
    data = base_plan()
    data["map"] = "../maps/open.map"
    (folder / "p.json").write_text(json.dumps(data))
    monkeypatch.chdir(tmp_path)  # not the plan's folder
    assert run_cli(capsys, "validate", "project/plans/p.json")[0] == 0
    # saved elsewhere, the map is named relative to the new folder, and the plan moves along
    plan = Plan.load(folder / "p.json")
    plan.save(tmp_path / "project" / "copy.json")
    assert json.loads((tmp_path / "project" / "copy.json").read_text())["map"] == "maps/open.map"
    os.replace(tmp_path / "project", tmp_path / "moved")
    assert run_cli(capsys, "validate", tmp_path / "moved" / "copy.json")[0] == 0


# --- envelope: the validator's own check against a brute force and the continuous check ----


@st.composite
def walks(draw):
    """2-4 robots walking randomly (waits and face steps) on an open 5 x 5 x 2 grid."""
    n, steps = draw(st.integers(2, 4)), draw(st.integers(1, 6))
    robots = []
    moves = [(0, 0, 0), (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    for i in range(n):
        cell = (draw(st.integers(0, 4)), draw(st.integers(0, 4)), draw(st.integers(0, 1)))
        cells = [cell]
        for _ in range(steps):
            d = draw(st.sampled_from(moves))
            nxt = tuple(c + e for c, e in zip(cell, d, strict=True))
            cell = nxt if all(0 <= v < m for v, m in zip(nxt, (5, 5, 2), strict=True)) else cell
            cells.append(cell)
        robots.append((f"r{i}", cells))
    radii = (draw(st.floats(0.1, 1.5)), draw(st.floats(0.1, 1.5)))
    return robots, radii


def _envelope_plan(robots, radii):
    from paretoswarm.plan import RobotPlan

    rps = []
    for name, cells in robots:
        goal = cells[-1]
        arrival = max((t + 1 for t, c in enumerate(cells) if c != goal), default=0)
        rps.append(RobotPlan(name, cells[0], goal, None, None, list(cells), arrival))
    makespan = len(robots[0][1]) - 1
    arrivals = [r.arrival for r in rps]
    return Plan(
        None,
        (0.5, 0.5, 0.6),
        (0, 0, 0),
        Fleet("envelope", Body("custom", *radii)),
        max(arrivals),
        sum(arrivals),
        0,
        rps,
    ), makespan


def _brute_force_clearance(plan) -> float:
    """The least scaled squared distance of any pair at 401 instants per step."""
    import numpy as np

    r = np.array([plan.envelope[0], plan.envelope[0], plan.envelope[1]])
    q = np.array([r_.schedule for r_ in plan.robots], dtype=float) * np.array(plan.cell_size) / r
    s = np.linspace(0, 1, 401)[:, None, None]
    least = np.inf
    for t in range(max(1, q.shape[1] - 1)):
        a, b = q[:, t], q[:, min(t + 1, q.shape[1] - 1)]
        pos = a[None] + s * (b - a)[None]  # (instants, robots, 3)
        for i in range(len(plan.robots)):
            for j in range(i + 1, len(plan.robots)):
                least = min(least, float(((pos[:, i] - pos[:, j]) ** 2).sum(axis=1).min()))
    return least


@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
@given(walks())
def test_the_envelope_check_agrees_with_a_brute_force(case):
    import numpy as np
    from paretoswarm.validate import validate_plan

    robots, radii = case
    plan, makespan = _envelope_plan(robots, radii)
    if plan.makespan != makespan:  # everyone waits at the end: the plan ends earlier
        robots = [(n, c[: plan.makespan + 1]) for n, c in robots]
        plan, _ = _envelope_plan(robots, radii)
    least = _brute_force_clearance(plan)
    if abs(least - 1) < 1e-2:  # too close to the boundary for a sampled oracle
        return
    problems = validate_plan(plan, np.zeros((5, 5, 2), dtype=bool))
    vertex = any("are both in" in p or "swap" in p for p in problems)
    envelope = any("inside the envelope" in p for p in problems)
    assert (vertex or envelope) == (least < 1), (problems, least)


def test_the_validator_finds_what_check_finds_on_an_envelope_plan(tmp_path, capsys):
    data = base_plan()
    data.update(collision="envelope", envelope=[0.6, 1.5], cell_size=[0.5, 0.5, 1.0])
    path = write_plan(tmp_path, data)
    check_code, _, check_err = run_cli(capsys, "check", path)
    validate_code, _, validate_err = run_cli(capsys, "validate", path)
    assert check_code == 1 and "intrude" in check_err
    assert validate_code == 1 and "inside the envelope" in validate_err


# --- names never become paths unsanitized -------------------------------------------------


@settings(max_examples=500, deadline=None)
@given(st.text(min_size=1, max_size=120))
def test_a_sanitized_name_stays_inside_its_folder(name):
    stem = safe_filename(name)
    assert stem and "/" not in stem and "\\" not in stem and "\0" not in stem and not stem.startswith(".")
    assert len(stem.encode()) <= 100
    folder = Path("/tmp/paretoswarm-out").resolve()
    assert (folder / (stem + ".csv")).resolve().parent == folder
    assert inside(folder, stem + ".csv").parent == folder


@settings(max_examples=200, deadline=None)
@given(st.lists(st.text(min_size=1, max_size=30), min_size=1, max_size=8, unique=True))
def test_distinct_names_get_distinct_files(names):
    files = file_names(names, ".csv")
    assert len({f.lower() for f in files.values()}) == len(names)


def test_a_plain_name_keeps_its_file_name():
    assert safe_filename("cf1") == "cf1" and safe_filename("drone_2.b-3") == "drone_2.b-3"
    assert safe_filename("../../evil") != "../../evil" and safe_filename("CON") != "CON"


def test_inside_refuses_an_escape(tmp_path):
    with pytest.raises(OutputError, match="outside"):
        inside(tmp_path, "../x.csv")


EVIL = ["../../evil_escape", "/tmp/paretoswarm-evil-absolute", "a/b", "..", "evil\\win", "CON", "cf1"]


@pytest.mark.parametrize("fmt", ["crazyswarm2", "cflib", "libmrp", "lacam"])
def test_export_writes_nothing_outside_its_folder_whatever_the_names(tmp_path, capsys, fmt):
    data = base_plan()
    cells = [[(1 + t, 1) for t in range(4)], [(1 + t, 3) for t in range(4)], [(4 - t, 2) for t in range(4)]]
    data["robots"] = [_robot(name, cells[k % 3]) for k, name in enumerate(EVIL[:3])]
    plan_file = write_plan(tmp_path, data)
    out = tmp_path / "x" / "y" / "out"
    out.mkdir(parents=True)
    before = {p for p in tmp_path.rglob("*")}
    code, _, err = run_cli(capsys, "export", fmt, plan_file, "--out", out)
    assert code == 0, err
    new = {p for p in tmp_path.rglob("*")} - before
    assert new and all(out in p.parents for p in new), sorted(map(str, new))
    assert not Path("/tmp/paretoswarm-evil-absolute.csv").exists()


@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
@given(
    st.lists(
        st.text(min_size=1, max_size=40).filter(lambda n: name_problem(n) is None), min_size=2, max_size=2, unique=True
    )
)
def test_no_robot_name_makes_an_export_write_outside_its_folder(names):
    import tempfile

    from paretoswarm.export import write_cflib

    data = base_plan()
    data["robots"] = data["robots"][:2]
    data.update(sum_of_costs=6)
    for r, name in zip(data["robots"], names, strict=True):
        r["name"] = name
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        (root / "open.map").write_text(OPEN_MAP)
        plan = Plan.loads(json.dumps(data), folder=root)
        out = root / "a" / "b" / "out"
        out.mkdir(parents=True)
        written = write_cflib(plan, out)
        found = {p for p in root.rglob("*") if p.is_file()} - {root / "open.map"}
        assert found and all(out in p.parents for p in found), sorted(map(str, found))
        assert set(written) <= found


def test_the_crazyswarm2_script_finds_the_sanitized_files(tmp_path, capsys):
    data = base_plan()
    data["robots"][0]["name"] = "../../evil_escape"
    plan_file = write_plan(tmp_path, data)
    out = tmp_path / "cs"  # a folder of its own: the export replaces it whole
    assert run_cli(capsys, "export", "crazyswarm2", plan_file, "--out", out)[0] == 0
    script = (out / "fly.py").read_text()
    assert "FLIGHT['files'][name]" in script  # the script finds its files through flight.json
    files = json.loads((out / "flight.json").read_text())["files"]
    assert set(files) == {"../../evil_escape", "b", "c"}
    assert all((out / "trajectories" / f"{f}_0.csv").is_file() for f in files.values())
    assert not (tmp_path / "evil_escape_0.csv").exists() and not (tmp_path.parent / "evil_escape_0.csv").exists()


# --- bounded reads -------------------------------------------------------------------------


def test_dev_zero_as_a_map_is_refused_without_reading_it(tmp_path, capsys):
    data = base_plan()
    data["map"] = "/dev/zero"
    del data["map_sha256"]
    code, _, err = run_cli(capsys, "validate", write_plan(tmp_path, data))
    assert code == 2 and "not a regular file" in err and one_line(err)


@pytest.mark.parametrize(
    ("name", "text", "words"),
    [
        ("huge.3dmap", "voxel 100000 100000 100000\n", "more than the limit"),
        ("huge.map", "type octile\nheight 1000000\nwidth 1000000\nmap\n", "more than the limit"),
        ("hex.map", "type hex\nheight 1\nwidth 1\nmap\n.\n", "not a square grid"),
    ],
)
def test_maps_beyond_the_policy_are_refused(tmp_path, capsys, name, text, words):
    (tmp_path / name).write_text(text)
    code, _, err = run_cli(capsys, "info", tmp_path / name)
    assert code == 2 and words in err and one_line(err), err


@pytest.mark.parametrize("kind", ["plan", "map"])
def test_a_file_beyond_the_size_limit_is_refused_before_reading(tmp_path, capsys, kind):
    from paretoswarm.limits import MAX_MAP_BYTES, MAX_PLAN_BYTES

    path = tmp_path / ("big.json" if kind == "plan" else "big.map")
    with path.open("wb") as f:  # sparse: no disk space, and reading it whole would take seconds
        f.truncate((MAX_PLAN_BYTES if kind == "plan" else MAX_MAP_BYTES) + 1)
    code, _, err = run_cli(capsys, "validate" if kind == "plan" else "info", path)
    assert code == 2 and "limit" in err and one_line(err), err


def test_a_plan_of_blank_space_is_refused_without_reading_it_whole(tmp_path, capsys):
    path = tmp_path / "blank.json"
    with path.open("wb") as f:
        f.write(b" " * (2 << 20))
        f.truncate(300 << 20)  # 300 MB: 2 MB of spaces, then (sparse) zero bytes
    code, _, err = run_cli(capsys, "validate", path)
    assert code == 2 and "first MB is blank" in err and one_line(err), err


# --- atomic writes -------------------------------------------------------------------------


def test_a_failing_rename_keeps_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "plan.json"
    target.write_text("old")

    def full_disk(src, dst):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr("paretoswarm.output.os.replace", full_disk)
    with pytest.raises(OutputError, match="No space left on device"):
        atomic_write(target, "new" * 1000)
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["plan.json"]


def test_a_failure_in_the_middle_of_a_write_keeps_the_old_file(tmp_path):
    target = tmp_path / "fig.png"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_bytes(b"half of it")
        raise RuntimeError("the writer failed")
    assert target.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["fig.png"]


def test_a_new_file_gets_the_usual_permissions(tmp_path):
    atomic_write(tmp_path / "a.txt", "x")
    umask = os.umask(0)
    os.umask(umask)
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o666 & ~umask


WRITER = """
import sys
from paretoswarm.output import atomic_write
target, big = sys.argv[1], "x" * 4_000_000
print("ready", flush=True)
k = 0
while True:
    k += 1
    atomic_write(target, '{"version": %d, "pad": "%s"}' % (k, big))
"""


def test_kill_9_at_any_moment_leaves_a_complete_file(tmp_path):
    target = tmp_path / "plan.json"
    target.write_text('{"version": 0, "pad": ""}')
    rng = random.Random(7)
    for _ in range(6):
        proc = subprocess.Popen([sys.executable, "-c", WRITER, str(target)], stdout=subprocess.PIPE, text=True)
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(rng.uniform(0.0, 0.4))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        proc.stdout.close()
        json.loads(target.read_text())  # complete: the old or a new version, never a mix
    leftovers = [p for p in tmp_path.iterdir() if p.name != "plan.json"]
    assert all(p.name.startswith(".plan.json.") for p in leftovers)  # a killed writer's temp file


# --- output locations: one rule, checked before any work -----------------------------------


@pytest.mark.parametrize(
    ("target", "words"),
    [
        ("{tmp}/a-file/dir/plan.json", "is not a folder"),
        ("{tmp}", "is a folder"),
        ("/dev/full", "not a regular file"),
        ("/proc/plan.json", "cannot create a file in /proc"),
    ],
)
def test_plan_checks_its_output_before_planning(tmp_path, capsys, target, words):
    (tmp_path / "a-file").write_text("not a folder")
    target = target.format(tmp=tmp_path)
    # the scenario does not exist: the output is checked first, so that is the error shown
    code, _, err = run_cli(capsys, "plan", tmp_path / "missing.yaml", "-o", target)
    assert code == 2 and words in err and one_line(err), err


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into read-only folders")
def test_a_read_only_folder_is_refused(tmp_path, capsys):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    code, _, err = run_cli(capsys, "plan", FIXTURES / "tiny.yaml", "-o", folder / "p.json")
    assert code == 2 and "permission denied" in err


@pytest.mark.parametrize(
    "args",
    [
        ("render", "{plan}", "-o", "{file}/x/plan.gif"),
        ("view", "{plan}", "-o", "{file}/x/viewer.html"),
        ("export", "libmrp", "{plan}", "--out", "{file}/x"),
        ("coordspace", "{plan}", "--pair", "a", "b", "-o", "{file}/x/c.png"),
        ("convert", str(FIXTURES / "tiny-movingai.map"), "{file}/x/t.map"),
    ],
)
def test_every_command_refuses_a_file_where_a_folder_must_be_and_creates_nothing(tmp_path, capsys, args):
    plan_file = write_plan(tmp_path, base_plan())
    (tmp_path / "a-file").write_text("not a folder")
    before = sorted(tmp_path.rglob("*"))
    code, _, err = run_cli(capsys, *(a.format(plan=plan_file, file=tmp_path / "a-file") for a in args))
    assert code == 2 and "a-file is not a folder" in err and one_line(err), err
    assert sorted(tmp_path.rglob("*")) == before


# --- one clear line for plain bad input ----------------------------------------------------


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("--paths", "-1"),
        ("--paths", "0"),
        ("--time-limit", "-inf"),
        ("--time-limit", "0"),
        ("--time-limit", "-1"),
        ("--time-limit", "nan"),
        ("--penalty", "nan"),
    ],
)
def test_bad_numbers_on_the_command_line_are_one_line(tmp_path, capsys, option, value):
    code, _, err = run_cli(capsys, "plan", FIXTURES / "tiny.yaml", "-o", tmp_path / "p.json", option, value)
    assert code == 2 and option in err and one_line(err), err
    assert not (tmp_path / "p.json").exists()


def test_the_yaml_follows_the_same_time_limit_rule(tmp_path, capsys):
    for value in ("-.inf", "-1", "0", ".nan"):
        text = (FIXTURES / "tiny.yaml").read_text() + f"planner: {{time_limit: {value}}}\n"
        (tmp_path / "tiny.map").write_text((FIXTURES / "tiny.map").read_text())
        (tmp_path / "s.yaml").write_text(text)
        code, _, err = run_cli(capsys, "plan", tmp_path / "s.yaml", "-o", tmp_path / "p.json")
        assert code == 2 and "time_limit" in err and one_line(err), (value, err)


@pytest.mark.parametrize(
    ("start", "words"),
    [
        ("[.nan, 1, 0]", "finite number"),
        ("['1', 1, 0]", "valid number"),
        ("[true, 1, 0]", "valid number"),
        ("[1, 1]", "has 2 coordinates, but the map has 2 planes"),
    ],
)
def test_bad_coordinates_are_one_line_with_the_line(tmp_path, capsys, start, words):
    (tmp_path / "tiny.map").write_text((FIXTURES / "tiny.map").read_text())
    text = f"map: tiny.map\nrobots:\n  - {{name: r1, start: {start}, goal: [3, 2, 0]}}\n"
    (tmp_path / "s.yaml").write_text(text)
    code, _, err = run_cli(capsys, "plan", tmp_path / "s.yaml", "-o", tmp_path / "p.json")
    assert code == 2 and words in err and "s.yaml:3" in err and one_line(err), err


def test_deeply_nested_yaml_is_one_line(tmp_path, capsys):
    (tmp_path / "s.yaml").write_text("map: " + "[" * 50_000 + "]" * 50_000 + "\n")
    code, _, err = run_cli(capsys, "plan", tmp_path / "s.yaml", "-o", tmp_path / "p.json")
    assert code == 2 and "nest" in err and one_line(err), err


def test_a_scen_naming_another_map_is_refused(tmp_path, capsys):
    (tmp_path / "m.map").write_text((FIXTURES / "tiny-movingai.map").read_text())
    code, _, err = run_cli(
        capsys,
        "plan",
        "--map",
        tmp_path / "m.map",
        "--scen",
        FIXTURES / "tiny.scen",
        "--agents",
        "1",
        "-o",
        tmp_path / "p.json",
    )
    assert code == 2 and "is for map 'tiny-movingai.map', not 'm.map'" in err and one_line(err), err


def test_agents_is_required_with_scen_and_refused_with_a_scenario(tmp_path, capsys):
    m, s = FIXTURES / "tiny-movingai.map", FIXTURES / "tiny.scen"
    code, _, err = run_cli(capsys, "plan", "--map", m, "--scen", s, "-o", tmp_path / "p.json")
    assert code == 2 and "--agents N" in err
    code, _, err = run_cli(capsys, "plan", FIXTURES / "tiny.yaml", "--agents", "3", "-o", tmp_path / "p.json")
    assert code == 2 and "without a SCENARIO" in err


@pytest.mark.parametrize(
    "args",
    [
        ("validate",),
        ("check",),
        ("render", "-o", "{tmp}/x.gif"),
        ("view", "-o", "{tmp}/x.html"),
        ("simulate",),
        ("export", "libmrp", "--out", "{tmp}/out"),
        ("coordspace", "--pair", "a", "b", "-o", "{tmp}/c.png"),
    ],
)
def test_a_non_utf8_plan_is_one_line_in_every_command(tmp_path, capsys, args):
    path = tmp_path / "p.json"
    path.write_bytes(b'{"format": "paretoswarm.plan/2", "map": "\xff\xfe"}')
    command, *rest = args
    if command == "export":
        full = [command, rest[0], path, *(a.format(tmp=tmp_path) for a in rest[1:])]
    else:
        full = [command, path, *(a.format(tmp=tmp_path) for a in rest)]
    code, _, err = run_cli(capsys, *full)
    assert code == 2 and "not a UTF-8 text file" in err and one_line(err), err


# --- small things a user notices -----------------------------------------------------------


def test_version_and_quiet(tmp_path, capsys):
    code, out, _ = run_cli(capsys, "--version")
    assert code == 0 and out.startswith("paretoswarm ") and out.strip().split()[1][0].isdigit()
    code, out, err = run_cli(capsys, "--quiet", "plan", FIXTURES / "tiny.yaml", "-o", tmp_path / "p.json")
    assert code == 0 and out == "" and err == "" and (tmp_path / "p.json").exists()


def test_counts_are_readable():
    assert cli._count(16) == "16" and cli._count(999_999) == "999999"
    assert cli._count(1.234e31) == "1.2e31" and cli._count(10**61) == "1e61"


def test_the_summary_says_what_was_asked_and_what_ran(tmp_path, capsys):
    code, out, err = run_cli(capsys, "plan", FIXTURES / "tiny.yaml", "--solver", "exact", "-o", tmp_path / "p.json")
    assert code == 0, err
    assert "asked exact, ran " in out or "ran exact" in out
    assert Plan.load(tmp_path / "p.json").planner["asked"] == "exact"


def test_piped_tables_are_not_cut_and_long_fleets_are_capped(tmp_path):
    long_name = "robot_with_a_name_much_longer_than_eighty_columns_" + "x" * 40
    rows = "\n".join(f"  - {{name: {long_name}{i}, start: [{1 + i}, 1, 0], goal: [{1 + i}, 3, 0]}}" for i in range(24))
    size = 27
    walls = ["1," * (size - 1) + "1"] + ["1," + "0," * (size - 2) + "1"] * 3 + ["1," * (size - 1) + "1"]
    (tmp_path / "m.map").write_text("\n".join(walls) + "\n")
    (tmp_path / "s.yaml").write_text(f"map: m.map\nrobots:\n{rows}\n")
    cmd = [sys.executable, "-m", "paretoswarm.cli", "plan", str(tmp_path / "s.yaml"), "-o", str(tmp_path / "p.json")]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=120)  # stdout is a pipe
    assert result.returncode == 0, result.stderr
    assert f"{long_name}0" in result.stdout and "…" not in result.stdout
    assert "20 of 24 robots shown" in result.stdout


def test_help_is_reflowed_and_shows_defaults():
    env = {**os.environ, "COLUMNS": "200"}
    cmd = [sys.executable, "-m", "paretoswarm.cli", "plan", "--help"]
    text = subprocess.run(cmd, capture_output=True, text=True, timeout=60, env=env).stdout
    assert "Exit code 3 (with the reason) when no plan exists or the time limit is reached before a" in text
    assert "[default: (scenario's, else 4); 1<=x<=64]" in text and "[default: plan.json]" in text


def test_help_and_version_import_no_heavy_library():
    probe = (
        "import sys\n"
        "from paretoswarm.cli import main\n"
        "try:\n    main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
        "heavy = [m for m in ('numpy', 'pydantic', 'matplotlib', 'plotly', 'yaml', 'rich') if m in sys.modules]\n"
        "print('HEAVY', heavy)\n"
    )
    for args in (["--help"], ["--version"], ["plan", "--help"]):
        out = subprocess.run([sys.executable, "-c", probe, *args], capture_output=True, text=True, timeout=60).stdout
        heavy = eval(out.split("HEAVY ", 1)[1])
        if args[0] == "plan":  # typer itself imports pydantic to read a command's options
            heavy = [m for m in heavy if m != "pydantic"]
        assert heavy == [], (args, out)


# --- an interrupt keeps the best plan so far -----------------------------------------------


def test_ctrl_c_saves_the_best_plan_marked_interrupted(tmp_path, capsys, monkeypatch):
    """The search is a stand-in that reports progress until told to stop, then returns a
    real (validated) plan, as the core does; the SIGINT is a real signal to this process."""
    import paretoswarm.planning as planning

    real_plan = planning.plan
    asked_to_stop = []

    def search(sc, deadline=None, progress=None, after_first=0.0):
        for k in range(200):
            if k == 3:
                os.kill(os.getpid(), signal.SIGINT)
            if progress("combinations", k, 7, k * 0.1):
                asked_to_stop.append(k)
                assert deadline.cancelled  # the interrupt cancels the command's one deadline
                return real_plan(sc)
            time.sleep(0.01)
        raise AssertionError("the search was never asked to stop")

    monkeypatch.setattr(planning, "plan", search)
    code, out, err = run_cli(capsys, "plan", FIXTURES / "tiny.yaml", "-o", tmp_path / "p.json")
    assert code == 130 and asked_to_stop, err
    saved = Plan.load(tmp_path / "p.json")
    assert saved.interrupted and "INTERRUPTED" in out
    assert run_cli(capsys, "validate", tmp_path / "p.json")[0] == 0


def test_ctrl_c_before_any_plan_says_so(tmp_path, capsys, monkeypatch):
    import paretoswarm.planning as planning
    from paretoswarm.errors import LimitReachedError

    def search(sc, deadline=None, progress=None, after_first=0.0):
        os.kill(os.getpid(), signal.SIGINT)
        while not progress("candidate paths", 0, None, 0.0):
            time.sleep(0.01)
        raise LimitReachedError("stopped before a first plan")

    monkeypatch.setattr(planning, "plan", search)
    code, _, err = run_cli(capsys, "plan", FIXTURES / "tiny.yaml", "-o", tmp_path / "p.json")
    assert code == 130 and "interrupted before any plan was found" in err and one_line(err)
    assert not (tmp_path / "p.json").exists()


def _crowded_scenario(folder: Path, robots: int = 25, seed: int = 1) -> Path:
    """A random 24 x 24 room (20 % obstacles) with ``robots`` robots: a search that runs
    for many seconds on this machine."""
    import numpy as np

    rng = np.random.default_rng(seed)
    n = 24
    blocked = rng.random((n, n)) < 0.2
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    rows = "\n".join(",".join("1" if blocked[x, y] else "0" for x in range(n)) for y in range(n))
    (folder / "r.map").write_text(rows + "\n")
    free = [(x, y) for x in range(n) for y in range(n) if not blocked[x, y]]
    pick = rng.permutation(len(free))
    lines = ["map: r.map", "robots:"]
    for i in range(robots):
        s, g = free[pick[i]], free[pick[robots + i]]
        lines.append(f"  - {{name: r{i}, start: [{s[0]}, {s[1]}, 0], goal: [{g[0]}, {g[1]}, 0]}}")
    (folder / "s.yaml").write_text("\n".join(lines) + "\n")
    return folder / "s.yaml"


def _interrupted(proc, what: str) -> tuple[str, str]:
    """Ctrl-C to ``proc``: its output, once it has exited 130 within seconds, no traceback."""
    proc.send_signal(signal.SIGINT)
    started = time.monotonic()
    out, err = proc.communicate(timeout=60)
    assert time.monotonic() - started < 10, f"{what} did not stop on Ctrl-C"
    assert proc.returncode == 130 and "Traceback" not in err, err
    return out, err


def test_a_real_sigint_stops_a_long_search_promptly(tmp_path):
    scenario = _crowded_scenario(tmp_path)
    # exact: the fixed-path proof over 25 robots runs long (auto would hand them to the MAPF
    # planner, done in a blink)
    cmd = [sys.executable, "-m", "paretoswarm.cli", "plan", str(scenario), "-o", str(tmp_path / "p.json")]
    proc = subprocess.Popen(
        [*cmd, "--solver", "exact", "--time-limit", "120"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    time.sleep(4.0)
    out, err = _interrupted(proc, "the search")
    if (tmp_path / "p.json").exists():  # a plan existed: saved, validated and marked
        assert Plan.load(tmp_path / "p.json").interrupted and "interrupted" in out
    else:
        assert "interrupted before any plan was found" in err


def test_a_real_sigint_during_the_refinement_keeps_the_plan_with_its_flight_so_far(tmp_path):
    # A room of 50 drones: planned in about a second, refined for ten or more; the
    # interrupt comes once the plan's table is out, while the flight is being refined.
    cli = [sys.executable, "-m", "paretoswarm.cli"]
    subprocess.run([*cli, "generate", "room", "--robots", "50", "--out", str(tmp_path), "-q"], check=True)
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    cmd = [*cli, "plan", str(tmp_path / "room.yaml"), "-o", str(tmp_path / "p.json"), "--time-limit", "120"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    shown = ""
    while "robots shown" not in shown and proc.poll() is None:
        shown = proc.stdout.readline()
    time.sleep(1.0)
    out, err = _interrupted(proc, "the refinement")
    assert "interrupted: the flight refined until then" in out, out
    plan = Plan.load(tmp_path / "p.json")
    assert plan.interrupted and plan.flight is not None
    assert plan.flight["stats"]["stopped"] == "cancelled"


def test_a_ctrl_c_once_the_plan_is_refined_still_writes_it_whole(tmp_path, capsys, monkeypatch):
    # The interrupt comes as the refined, validated plan is being written: the command
    # writes it whole (not marked interrupted: nothing was cut short) and exits 130.
    cli_args = ["generate", "room", "--robots", "3", "--out", tmp_path, "-q"]
    assert run_cli(capsys, *cli_args)[0] == 0
    save = Plan.save

    def interrupted_save(self, path, *args, **kwargs):
        signal.raise_signal(signal.SIGINT)
        return save(self, path, *args, **kwargs)

    monkeypatch.setattr(Plan, "save", interrupted_save)
    code, out, err = run_cli(capsys, "plan", tmp_path / "room.yaml", "-o", tmp_path / "p.json")
    assert code == 130 and "Traceback" not in err, err
    plan = Plan.load(tmp_path / "p.json")
    assert plan.flight is not None and plan.flight["stats"]["stopped"] is None and not plan.interrupted


# --- the viewer: one-plane maps from the top, large fleets kept apart -----------------------


def test_a_one_plane_map_is_viewed_from_the_top_and_fits(tmp_path):
    import numpy as np
    from paretoswarm.viz.viewer import plan_figure

    plan = Plan.loads(json.dumps(base_plan()), folder=tmp_path)
    blocked = np.ones((6, 5, 1), dtype=bool)
    blocked[1:5, 1:4] = False
    fig, pos = plan_figure(plan, blocked)
    assert {t.type for t in fig.data} == {"heatmap", "scatter"}  # 2D, no perspective scene
    x0, x1 = fig.layout.xaxis.range
    y0, y1 = fig.layout.yaxis.range
    assert fig.layout.yaxis.scaleanchor == "x"  # equal axes
    assert x0 < 0 < 5 < x1 and y0 < 0 < 4 < y1  # every cell of the map, robots included
    assert ((pos[..., 0] > x0) & (pos[..., 0] < x1) & (pos[..., 1] > y0) & (pos[..., 1] < y1)).all()


def test_a_multi_plane_map_keeps_the_3d_scene():
    import numpy as np
    from paretoswarm.viz.viewer import plan_figure

    plan = Plan.loads(json.dumps(base_plan()))
    fig, _ = plan_figure(plan, np.zeros((6, 5, 2), dtype=bool))
    assert "scatter3d" in {t.type for t in fig.data}


@pytest.mark.parametrize("n", [4, 10, 11, 50, 300])
def test_the_palette_keeps_a_large_fleet_apart(n):
    from paretoswarm.viz.viewer import palette

    colours = palette(n)
    assert len(colours) == n and len(set(colours)) == n

    def rgb(c):
        return [int(c[k : k + 2], 16) for k in (1, 3, 5)]

    # neighbours in the fleet's order (often neighbours on the map too) differ clearly
    for a, b in zip(colours, colours[1:], strict=False):
        assert sum(abs(u - v) for u, v in zip(rgb(a), rgb(b), strict=True)) > 60, (a, b)
