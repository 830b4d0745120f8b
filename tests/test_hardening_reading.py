"""Fast reading of plans: the fast JSON parser reads every document as the standard library
does or hands it back, a plan read whole is the plan streamed (and refused with the same
message), the viewer's page of a compactly read plan is the page of the plan, and ``view``
imports no scenario reader."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from paretoswarm.errors import FormatError
from paretoswarm.jsonfast import NOT_READ, loads_exact

JSON_VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(min_value=-(1 << 80), max_value=1 << 80)  # beyond 64 bits too
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=5), inner, max_size=4),
    max_leaves=20,
)


@settings(max_examples=200, deadline=None)
@given(JSON_VALUES)
def test_the_fast_parser_reads_what_the_standard_library_reads(value):
    text = json.dumps(value)
    found = loads_exact(text.encode("utf-8"))
    assert found is NOT_READ or found == json.loads(text)
    assert found is not NOT_READ or "\\ud8" in text.lower() or "\\udc" in text.lower()  # only lone surrogates


@pytest.mark.parametrize(
    "data",
    [b"NaN", b"[Infinity]", b"\xef\xbb\xbf{}", b'"\\ud800"', b"1e400", b"[1,", b"[" * 2000 + b"]" * 2000, b"\xff"],
)
def test_the_fast_parser_hands_back_what_it_would_read_otherwise(data):
    assert loads_exact(data) is NOT_READ


def test_the_fast_parser_keeps_integers_beyond_64_bits_exact():
    assert loads_exact(b"[123456789012345678901234567890]") == [123456789012345678901234567890]


@pytest.fixture(scope="module")
def doughnut_plan(tmp_path_factory):
    """A plan with fixed paths (so the table's backs are counted) and waits."""
    import paretoswarm as ps
    from paretoswarm.examples import example_path

    path = tmp_path_factory.mktemp("plan") / "plan.json"
    ps.plan(ps.load_scenario(example_path("doughnut.yaml"))).save(path)
    return path


def _compact_fields(compact):
    return [
        (r.name, r.start, r.goal, None if r.path is None else r.path.tolist(), r.path_index, r.schedule.tolist())
        for r in compact.robots
    ], compact.header


def test_a_plan_read_whole_is_the_plan_streamed(doughnut_plan):
    from paretoswarm.formats.plan_compact import read_compact_plan

    assert _compact_fields(read_compact_plan(doughnut_plan, whole=True)) == _compact_fields(
        read_compact_plan(doughnut_plan)
    )


def _edit_first_robot(field, value):
    def edit(data):
        data["robots"][0][field] = value

    return edit


@pytest.mark.parametrize(
    "edit",
    [
        _edit_first_robot("schedule", [[1, True, 0]]),
        _edit_first_robot("schedule", [[1, 1.0, 0]]),
        _edit_first_robot("schedule", [[1, 1 << 70, 0]]),
        _edit_first_robot("schedule", [[1, 1 << 40, 0]]),
        _edit_first_robot("schedule", [[1, 1]]),
        _edit_first_robot("schedule", []),
        _edit_first_robot("path", [[0, 0, "0"]]),
        _edit_first_robot("name", "r\x1b[2J"),
        lambda d: d["robots"].append(dict(d["robots"][0])),  # a name used twice
        lambda d: d.update(robots="many"),
        lambda d: d.update(format="paretoswarm.plan/9"),
        lambda d: d["robots"][0].pop("arrival"),
    ],
)
def test_a_plan_read_whole_is_refused_as_the_plan_streamed(tmp_path, doughnut_plan, edit):
    from paretoswarm.formats.plan_compact import read_compact_plan

    data = json.loads(doughnut_plan.read_text())
    edit(data)
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(data))
    messages = []
    for whole in (False, True):
        with pytest.raises(FormatError) as caught:
            read_compact_plan(path, whole=whole)
        messages.append(str(caught.value))
    assert messages[0] == messages[1]


@pytest.mark.parametrize("refined", [False, True])
def test_the_page_of_a_compactly_read_plan_is_the_page_of_the_plan(tmp_path, doughnut_plan, refined):
    from conftest import FIXTURES
    from paretoswarm.formats import load_map
    from paretoswarm.plan import Plan
    from paretoswarm.viz import write_viewer
    from paretoswarm.viz.viewer import load_viewable

    path = FIXTURES / "tiny-2d-refined.plan.json" if refined else doughnut_plan
    plan = Plan.load(path)
    # the table's backs are compared too, and a refined flight's frames
    assert plan.flight is not None if refined else any(r.backs is not None for r in plan.robots)
    blocked = load_map(plan.map).blocked
    compact = load_viewable(path)
    assert compact.header.map == plan.map
    pages = [write_viewer(p, blocked, tmp_path / f"{k}.html").read_bytes() for k, p in enumerate((plan, compact))]
    assert pages[0] == pages[1]


_PROBE = (
    "import sys\n"
    "from paretoswarm.cli import main\n"
    "try:\n    main(sys.argv[2:])\nexcept SystemExit:\n    pass\n"
    "print('LOADED', [m for m in sys.argv[1].split(',') if m in sys.modules])\n"
)


@pytest.mark.parametrize(
    "command, not_loaded",
    [
        (["view", "{plan}", "-o", "{tmp}/v.html", "-q"], "yaml,matplotlib,paretoswarm.formats.scenario_yaml,"
         "paretoswarm.viz.render,paretoswarm.planning"),
        (["check", "{plan}", "-q"], "rich,yaml,matplotlib,plotly"),  # a quiet check makes no table
    ],
)  # fmt: skip
def test_a_command_imports_only_what_it_uses(tmp_path, doughnut_plan, command, not_loaded):
    args = [a.format(plan=doughnut_plan, tmp=tmp_path) for a in command]
    done = subprocess.run(
        [sys.executable, "-c", _PROBE, not_loaded, *args], capture_output=True, text=True, timeout=120
    )
    assert done.stdout.split("LOADED ", 1)[1].strip() == "[]", (done.stdout, done.stderr)
    assert command[0] != "view" or (tmp_path / "v.html").is_file(), done.stderr


@pytest.mark.parametrize("enabled", [True, False])
def test_reading_leaves_the_collector_as_it_found_it(tmp_path, doughnut_plan, enabled):
    import gc

    from paretoswarm.formats.plan_compact import read_compact_plan
    from paretoswarm.plan import Plan

    broken = tmp_path / "broken.json"
    broken.write_text(doughnut_plan.read_text().replace('"schedule"', '"schedule": 1, "x"', 1))
    (gc.enable if enabled else gc.disable)()
    try:
        for read in (Plan.load, read_compact_plan, lambda p: read_compact_plan(p, whole=True)):
            read(doughnut_plan)
            with pytest.raises(FormatError):
                read(broken)
            assert gc.isenabled() == enabled
    finally:
        gc.enable()
