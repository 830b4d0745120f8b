"""The command line as a user runs it: output, files written, one-line errors, exit codes."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import data_file
from paretoswarm import load_map


def run(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "paretoswarm.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=120
    )


def assert_one_line_error(result, code: int, words: str):
    assert result.returncode == code, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr and words in lines[0]


def test_help_lists_every_command():
    result = run("--help")
    assert result.returncode == 0
    commands = ("paths", "plan", "validate", "info", "convert", "demo", "schema")
    for command in commands:
        assert command in result.stdout
    for command in commands:
        assert run(command, "--help").returncode == 0


def test_demo_plans_and_writes_a_valid_plan(tmp_path):
    result = run("demo", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    for name in ("cf1", "cf2", "cf3", "cf4"):
        assert name in result.stdout
    assert "makespan" in result.stdout and "proven minimal" in result.stdout
    assert run("validate", str(tmp_path / "paretoswarm-demo" / "plan.json")).returncode == 0


def test_paths_writes_json(tmp_path, fixtures):
    out = tmp_path / "paths.json"
    result = run("paths", str(fixtures / "tiny.yaml"), "--k", "2", "--penalty", "3", "-o", str(out))
    assert result.returncode == 0, result.stderr
    data = json.loads(out.read_text())
    assert data["format"] == "paretoswarm.paths/1" and data["k"] == 2 and data["penalty"] == 3
    r1 = data["robots"][0]
    assert r1["name"] == "r1" and r1["paths"][0][0] == [1, 1, 0] and r1["paths"][0][-1] == [3, 2, 0]


def test_info_reports_components(fixtures):
    result = run("info", str(fixtures / "tiny.map"))
    assert result.returncode == 0
    assert "5 x 4 x 2" in result.stdout and "components" in result.stdout


def test_convert_thesis_to_movingai_and_back(tmp_path):
    source = data_file("thesis-maps", "bump.map")
    ai, back = tmp_path / "bump-ai.map", tmp_path / "bump-back.map"
    assert run("convert", str(source), str(ai)).returncode == 0
    assert load_map(ai).format == "movingai"
    assert run("convert", str(ai), str(back)).returncode == 0
    np.testing.assert_array_equal(load_map(back).blocked, load_map(source).blocked)


def test_convert_3dmap_to_thesis_adds_the_ring(tmp_path, fixtures):
    out = tmp_path / "v.map"
    result = run("convert", str(fixtures / "tiny.3dmap"), str(out))
    assert result.returncode == 0 and "ring added" in result.stdout
    world = load_map(out)
    assert world.format == "thesis" and world.dims == (5, 5, 2) and world.blocked[2, 2, 0]


def test_convert_3d_to_movingai_is_refused(tmp_path, fixtures):
    result = run("convert", str(fixtures / "tiny.3dmap"), str(tmp_path / "x.map"), "--to", "movingai")
    assert_one_line_error(result, 2, "one plane")


def test_schema_is_json():
    result = run("schema")
    assert "robots" in json.loads(result.stdout)["properties"]


@pytest.mark.parametrize(
    ("args", "code", "words"),
    [
        (("info", "missing.map"), 2, "cannot read"),
        (("paths", "missing.yaml"), 2, "cannot read the scenario"),
        (("paths", "tiny.yaml", "--heuristic", "l3"), 2, "l3"),
        (("paths", "tiny.yaml", "--bogus"), 2, "--bogus"),
        (("nonsense",), 2, "nonsense"),
    ],
)
def test_errors_are_one_line(fixtures, args, code, words):
    assert_one_line_error(run(*args, cwd=fixtures), code, words)


def test_malformed_map_error_names_file_and_line(tmp_path):
    bad = tmp_path / "bad.map"
    bad.write_text("1,1,1\n1,0,1\n1,1\n")
    assert_one_line_error(run("info", str(bad)), 2, f"{bad}:3:")


def test_unreachable_goal_exits_3(tmp_path):
    (tmp_path / "split.map").write_text("1,1,1,1,1\n1,0,1,0,1\n1,1,1,1,1\n")
    (tmp_path / "s.yaml").write_text("map: split.map\nrobots:\n  - {name: a, start: [1, 1, 0], goal: [3, 1, 0]}\n")
    assert_one_line_error(run("paths", str(tmp_path / "s.yaml")), 3, "not reachable")
