"""Hardening leftovers: inputs read only as far as a command needs them, option bounds on
every command, and the messages of errors raised once planning started."""

from __future__ import annotations

from pathlib import Path

import pytest
from cli_run import one_line, run_cli
from paretoswarm.errors import FormatError
from paretoswarm.formats import read_3dscen, read_movingai_map, read_movingai_scen, scenario_from_movingai

DATA = Path(__file__).parent / "data" / "movingai"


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


# --- option bounds: refused in one line before anything runs ---------------------------------

BEYOND_SEED = str(1 << 64)
SEEDED = [
    ("plan", "s.yaml", "--seed"),
    ("simulate", "p.json", "--seed"),
    ("generate", "room", "--seed"),
]


@pytest.mark.parametrize("command, first, option", SEEDED)
@pytest.mark.parametrize("value", [BEYOND_SEED, "-1"])
def test_every_seed_has_one_rule(capsys, tmp_path, command, first, option, value):
    out = ["--out", tmp_path] if command == "generate" else []
    code, _, err = run_cli(capsys, command, first, option, value, *out, "-q")
    assert code == 2 and one_line(err) and "--seed" in err


# Every float option of the command line: (command, its first argument, option).
FLOATS = [
    ("plan", "s.yaml", "--time-limit"),
    ("plan", "s.yaml", "--margin"),
    ("plan", "s.yaml", "--penalty"),
    ("plan", "s.yaml", "--cell-size"),
    ("paths", "s.yaml", "--penalty"),
    ("pareto", "p.json", "--time-limit"),
    ("simulate", "p.json", "--noise"),
    ("simulate", "p.json", "--tolerance"),
    ("compare", "s.yaml", "--noise"),
    ("ros2", "p.json", "--tolerance"),
]


def _odd(option: str) -> list[str]:
    """The odd values ``option`` refuses: inf is "no time limit" and 1e308 a penalty
    honoured (every reuse avoided at any cost)."""
    values = ["nan", "-inf", "-1"]
    values += [] if option == "--time-limit" else ["inf"]
    values += [] if option == "--penalty" else ["1e308"]
    return values


@pytest.mark.parametrize(
    "command, first, option, value",
    [(*case, v) for case in [*FLOATS, ("export", "crazyswarm2", "--height")] for v in _odd(case[2])],
)
def test_odd_floats_are_refused_in_one_line(capsys, command, first, option, value):
    args = [command, first, "p.json"] if command == "export" else [command, first]
    code, _, err = run_cli(capsys, *args, option, value, "-q")
    assert code == 2 and one_line(err) and option in err, err


@pytest.mark.parametrize(
    "args",
    [
        ["pareto", "p.json", "--max-points", str(10**20)],
        ["pareto", "p.json", "--paths", str(10**20)],
        ["compare", "s.yaml", "--seeds", str(10**20)],
        ["compare", "s.yaml", "--seeds", "100000"],
        ["compare", "s.yaml", "--seeds", "-1"],
        ["compare", "--random-rooms", "1000"],
        ["compare", "--random-rooms", "-1"],
        ["sweep", "s.yaml", "--workers", "-1"],
        ["sweep", "s.yaml", "--workers", "0"],
        ["sweep", "s.yaml", "--workers", "1000"],
        ["sweep", "s.yaml", "--workers", str(10**20)],
    ],
)
def test_counts_beyond_reason_are_refused_in_one_line(capsys, args):
    code, _, err = run_cli(capsys, *args, "-q")
    option = next(a for a in args if a.startswith("--"))
    assert code == 2 and one_line(err) and option in err, err


def test_lengths_in_a_scenario_are_bounded(tmp_path):
    from paretoswarm.formats import load_scenario

    examples = Path(__file__).parents[1] / "python" / "paretoswarm" / "examples"
    text = (examples / "doughnut.yaml").read_text()
    (tmp_path / "doughnut.map").write_text((examples / "doughnut.map").read_text())
    for extra in ("cell_size: 1.0e+308\n", "fleet:\n  margin: 1.0e+300\n", "fleet:\n  speed: 1.0e+300\n"):
        (tmp_path / "s.yaml").write_text(text + extra)
        with pytest.raises(FormatError, match="less than or equal"):
            load_scenario(tmp_path / "s.yaml")


def test_a_plan_file_with_an_enormous_margin_is_refused():
    from paretoswarm.errors import InvalidInputError
    from paretoswarm.fleet import Margin

    with pytest.raises(InvalidInputError, match="from 0 to 10000"):
        Margin(given=1e308)


# --- messages of errors raised once planning started -----------------------------------------


def test_an_error_after_planning_started_is_one_line_without_a_blank_one(capsys, monkeypatch, tmp_path):
    import paretoswarm.planning
    from paretoswarm.errors import NoSolutionError
    from paretoswarm.examples import example_path

    def no_plan(*args, **kwargs):
        raise NoSolutionError("no plan found within the time limit")

    monkeypatch.setattr(paretoswarm.planning, "plan", no_plan)
    code, _, err = run_cli(capsys, "plan", example_path("doughnut.yaml"), "-o", tmp_path / "p.json")
    assert code == 3
    assert err.startswith("paretoswarm: error: no plan found") and one_line(err), repr(err)


@pytest.mark.parametrize("where", ["before", "after"])
def test_quiet_goes_before_or_after_the_command(capsys, tmp_path, where):
    from paretoswarm.examples import example_path

    args = ["plan", example_path("doughnut.yaml"), "-o", tmp_path / "p.json"]
    args = ["-q", *args] if where == "before" else [*args, "-q"]
    code, out, err = run_cli(capsys, *args)
    assert (code, out, err) == (0, "", "")


# --- garbage plans are refused by every command, not only by validate -------------------------


@pytest.fixture(scope="module")
def doughnut_plan_file(tmp_path_factory):
    import paretoswarm as ps
    from paretoswarm.examples import example_path

    folder = tmp_path_factory.mktemp("plan")
    path = folder / "plan.json"
    ps.plan(ps.load_scenario(example_path("doughnut.yaml"))).save(path)
    return path


def _edited(plan_file: Path, folder: Path, edit) -> Path:
    import json

    data = json.loads(plan_file.read_text())
    edit(data)
    out = folder / "edited.json"
    out.write_text(json.dumps(data))
    return out


@pytest.mark.parametrize("command", [["check"], ["simulate"], ["export", "crazyswarm2"], ["view"], ["validate"]])
@pytest.mark.parametrize(
    "edit, words",
    [
        (lambda d: d.update(robots=[]), "has no robots"),
        (lambda d: d.pop("map_sha256"), "map_sha256 is missing"),
        (lambda d: d["robots"][0]["schedule"].pop(), "schedule has 22 steps, expected makespan + 1 = 23"),
    ],
)
def test_every_command_refuses_a_plan_without_robots_or_digest(
    capsys, tmp_path, monkeypatch, doughnut_plan_file, command, edit, words
):
    monkeypatch.chdir(tmp_path)  # a command that wrongly accepted it writes here, not into the repository
    plan = _edited(doughnut_plan_file, tmp_path, edit)
    code, _, err = run_cli(capsys, *command, plan, "-q")
    assert code in (1, 2) and one_line(err) and words in err, err


# --- a YAML scenario's bounds are counted over the parser's events, before composing ----------


def _laughs(levels: int) -> str:
    """Nested aliases, each level four times the one before ("billion laughs")."""
    names = [f"l{k}" for k in range(levels + 1)]
    lines = [f"{names[0]}: &{names[0]} [1, 2, 3, 4]"]
    lines += [f"{b}: &{b} [*{a}, *{a}, *{a}, *{a}]" for a, b in zip(names, names[1:], strict=False)]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    "text, line, words",
    [
        ("robots:\n" + "  - 1\n" * 10_001, 10_002, "more than 10,000 items"),
        (_laughs(12), 10, "more than 1,000,000 values"),
        ("a: &a [1, *a]\n", 1, "inside what it names"),
        ("a: " + "[" * 40 + "]" * 40 + "\n", 1, "nested more than 32"),
    ],
)
def test_yaml_bounds_are_refused_before_anything_is_composed(monkeypatch, text, line, words):
    from paretoswarm.formats import yaml_bounded

    def never(*args):
        raise AssertionError("composed a node")

    monkeypatch.setattr(yaml_bounded.BoundedComposer, "compose_node", never)
    with pytest.raises(FormatError, match=rf"s.yaml:{line}: not a scenario YAML: .*{words}"):
        yaml_bounded.load_yaml(text, "s.yaml")


@pytest.mark.parametrize(
    "bad, words",
    [
        ([1, 2, True], "must be a cell"),
        ([1, 2.0, 3], "must be a cell"),
        ([1, 2], "must be a cell"),
        ([1, 2, 1 << 40], "beyond any map"),
        ([1, 2, 1 << 70], "beyond any map"),
        ((1, 2, 3), "must be a cell"),
    ],
)
def test_the_fast_cell_check_names_the_bad_cell(bad, words):
    from paretoswarm.plan import InvalidPlanError, _Reader

    cells = [[0, 0, 0]] * 5 + [bad] + [[1, 1, 1]]
    with pytest.raises(InvalidPlanError, match=rf"schedule\[5\] .*{words}|schedule\[5\] {words}"):
        _Reader("p.json").cells(cells, "schedule")
    assert _Reader("p.json").cells([[0, 0, 0], [1, -2, 3]], "schedule") == [(0, 0, 0), (1, -2, 3)]


# --- check's summary speaks of what it measured -----------------------------------------


def test_check_never_prints_an_infinite_clearance(capsys, tmp_path):
    # Pairs are measured only within twice the envelope: the doughnut's default plan keeps
    # every pair farther from the bodies than that, which check said as "inf".
    from paretoswarm.examples import example_path

    plan = tmp_path / "plan.json"
    assert run_cli(capsys, "-q", "plan", example_path("doughnut.yaml"), "--no-smooth", "-o", plan)[0] == 0
    code, out, err = run_cli(capsys, "check", plan)
    assert code == 0, err
    summary = out.strip().splitlines()[-1]
    assert "no pair comes inside the envelope" in summary, out
    assert not summary.rstrip().endswith("inf") and "bodies inf" not in summary, summary


@pytest.mark.parametrize(
    "first, words",
    [
        ("version 1 extra", "the version line holds 2 values after 'version'"),
        ("version", "the version line holds no version"),
        ("version 1.5", "scenario version '1.5' is not one paretoswarm reads"),
        ("version 1e0", "scenario version text of 3 characters is not one"),
    ],
)
def test_a_scen_version_line_is_refused_in_plain_words(tmp_path, first, words):
    rows = (DATA / "random-32-32-20-random-1.scen").read_text().splitlines()
    path = tmp_path / "odd.scen"
    path.write_text("\n".join([first, *rows[1:3]]) + "\n")
    with pytest.raises(FormatError, match=":1: " + words.replace("(", r"\(").replace(".", r"\.")) as caught:
        read_movingai_scen(path, read_movingai_map(DATA / "random-32-32-20.map"))
    assert "\n" not in str(caught.value)


def test_a_plan_whose_schedule_leaves_its_path_is_shown_or_refused_in_one_line(capsys, tmp_path, doughnut_plan_file):
    def leave(data):
        data["robots"][0]["schedule"][1] = [50, 50, 0]  # a cell off its fixed path (and the map)

    plan = _edited(doughnut_plan_file, tmp_path, leave)
    code, _, err = run_cli(capsys, "view", plan, "-o", tmp_path / "v.html", "-q")
    assert code == 0 and err == "", err
    assert "<td>—</td></tr>" in (tmp_path / "v.html").read_text()  # its backs are not counted
    code, _, err = run_cli(capsys, "validate", plan)
    assert code == 1 and one_line(err), err  # the validator says what is wrong
    code, _, err = run_cli(capsys, "coordspace", plan, "--pair", "cf1", "cf2", "-o", tmp_path / "c.png")
    assert code == 2 and one_line(err) and "leaves its route at (50, 50, 0)" in err, err


def _log_an_error_as_dask_does() -> bool:
    import logging

    try:
        raise ConnectionError("Stream is closed")
    except ConnectionError:
        logging.getLogger("distributed.worker").error("heartbeat failed", exc_info=True)
    return True


def test_dask_errors_logged_in_a_sweep_reach_no_terminal(capfd):
    """A worker's heartbeat that races the closing scheduler logs a traceback at ERROR after
    a command that succeeded (compare, once in 1,301 runs of the fuzz harness): the sweep's
    cluster keeps Dask's logs to CRITICAL, since a run's failure comes back as its row."""
    from paretoswarm.sweep.runner import dask_client

    with dask_client(workers=1) as client:
        assert client.submit(_log_an_error_as_dask_does, pure=False).result(timeout=60)
        _log_an_error_as_dask_does()  # and in this process
    err = capfd.readouterr().err
    assert "Traceback" not in err and "heartbeat failed" not in err, err
