"""Hardening against hostile and careless use, outside the command line's own code: output
locations and atomic files and folders, the page server, the readers' limits and messages,
the one rule for robot names, and the validator and viewer at size."""

from __future__ import annotations

import errno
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
from paretoswarm import output
from paretoswarm.errors import OutputError
from paretoswarm.output import (
    MANIFEST,
    atomic_folder,
    atomic_path,
    atomic_write,
    check_output_dir,
    check_output_file,
    check_output_folder,
    sweep,
)

FIXTURES = Path(__file__).parent / "fixtures"


def tree(folder: Path) -> dict[str, str]:
    """Every file below ``folder`` (relative path: text), links not followed."""
    return {p.relative_to(folder).as_posix(): p.read_text() for p in sorted(folder.rglob("*")) if p.is_file()}


# --- missing folders are created below an existing writable one ----------------------------


def test_a_missing_folder_is_created_for_a_file(tmp_path):
    target = tmp_path / "new" / "deeper" / "plan.json"
    atomic_write(target, "x")
    assert target.read_text() == "x"
    with atomic_path(tmp_path / "other" / "fig.png") as tmp:
        tmp.write_bytes(b"png")
    assert (tmp_path / "other" / "fig.png").read_bytes() == b"png"


def test_a_check_creates_nothing_it_leaves_behind(tmp_path):
    assert check_output_file(tmp_path / "a" / "b" / "plan.json") == tmp_path / "a" / "b" / "plan.json"
    check_output_dir(tmp_path / "c" / "d")
    check_output_folder(tmp_path / "e" / "f")
    assert list(tmp_path.iterdir()) == []


def test_a_failed_write_removes_the_folders_it_created(tmp_path):
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "a" / "b" / "fig.png"):
        raise RuntimeError("the writer failed")
    with pytest.raises(RuntimeError), atomic_folder(tmp_path / "c" / "out"):
        raise RuntimeError("the exporter failed")
    assert list(tmp_path.iterdir()) == []


def test_a_file_where_a_folder_must_be_is_refused(tmp_path):
    (tmp_path / "f").write_text("a file")
    for check in (
        lambda: check_output_file(tmp_path / "f" / "x" / "p.json"),
        lambda: atomic_write(tmp_path / "f" / "x" / "p.json", "x"),
        lambda: check_output_folder(tmp_path / "f" / "out"),
        lambda: check_output_dir(tmp_path / "f"),
    ):
        with pytest.raises(OutputError, match="is not a folder"):
            check()


def test_plan_writes_into_a_folder_it_creates(tmp_path, capsys):
    (tmp_path / "tiny.map").write_text((FIXTURES / "tiny.map").read_text())
    (tmp_path / "s.yaml").write_text((FIXTURES / "tiny.yaml").read_text())
    target = tmp_path / "flight" / "day1" / "plan.json"
    code, _, err = run_cli(capsys, "plan", tmp_path / "s.yaml", "-o", target)
    assert code == 0, err
    assert run_cli(capsys, "validate", target)[0] == 0


# --- the temporary file cannot be made: one line, before the work --------------------------


@pytest.mark.parametrize("make", ["check", "atomic_write", "atomic_path"])
def test_a_virtual_file_system_is_one_output_error(make):
    target = Path("/proc/paretoswarm-test.json")
    with pytest.raises(OutputError, match="cannot write /proc/paretoswarm-test.json"):
        if make == "check":
            check_output_file(target)
        elif make == "atomic_write":
            atomic_write(target, "x")
        else:
            with atomic_path(target):
                pass


@pytest.mark.parametrize("make", ["check", "atomic_write", "atomic_path", "atomic_folder"])
def test_no_inodes_left_is_one_output_error(tmp_path, monkeypatch, make):
    real_open, real_mkdir = os.open, os.mkdir

    def no_inode(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    def open_without_inodes(path, flags, *args, **kwargs):
        if flags & (os.O_CREAT | getattr(os, "O_TMPFILE", 0)) and str(path).startswith(str(tmp_path)):
            no_inode()
        return real_open(path, flags, *args, **kwargs)

    def mkdir_without_inodes(path, *args, **kwargs):
        if str(path).startswith(str(tmp_path)):
            no_inode()
        return real_mkdir(path, *args, **kwargs)

    monkeypatch.setattr(output.os, "open", open_without_inodes)
    monkeypatch.setattr(output.os, "mkdir", mkdir_without_inodes)
    with pytest.raises(OutputError, match="No space left on device"):
        if make == "check":
            check_output_file(tmp_path / "p.json")
        elif make == "atomic_write":
            atomic_write(tmp_path / "p.json", "x")
        elif make == "atomic_path":
            with atomic_path(tmp_path / "fig.png"):
                pass
        else:
            with atomic_folder(tmp_path / "out"):
                pass


def test_a_full_disk_is_found_by_the_check(tmp_path, monkeypatch):
    real_write = os.write

    def full(fd, data):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(output.os, "write", full)
    with pytest.raises(OutputError, match="No space left on device"):
        check_output_file(tmp_path / "p.json")
    monkeypatch.setattr(output.os, "write", real_write)
    assert list(tmp_path.iterdir()) == []


def test_plan_checks_a_virtual_file_system_before_reading_its_input(tmp_path, capsys):
    # the scenario does not exist: the output is checked first, so that is the error shown
    code, _, err = run_cli(capsys, "plan", tmp_path / "missing.yaml", "-o", "/proc/plan.json")
    assert code == 2 and "cannot create a file in /proc" in err and one_line(err), err


# --- leftovers: none from atomic_write, recognisable and swept from the others -------------

FILE_WRITER = """
import sys
from paretoswarm.output import atomic_write, atomic_path
target, mode, big = sys.argv[1], sys.argv[2], "x" * 3_000_000
print("ready", flush=True)
k = 0
while True:
    k += 1
    text = '{"version": %d, "pad": "%s"}' % (k, big)
    if mode == "write":
        atomic_write(target, text)
    else:
        with atomic_path(target) as tmp:
            tmp.write_text(text)
"""


def _kill_at_random(args, rng, tries, longest=0.3):
    """Start the writer ``tries`` times and kill it (SIGKILL) at a random moment once it is
    ready, within ``longest`` seconds."""
    for _ in range(tries):
        proc = subprocess.Popen([sys.executable, "-c", *args], stdout=subprocess.PIPE, text=True)
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(rng.uniform(0.0, longest))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        proc.stdout.close()
        yield


@pytest.mark.skipif(not hasattr(os, "O_TMPFILE"), reason="no O_TMPFILE on this system")
def test_kill_9_during_atomic_write_leaves_at_most_a_recognisable_file_the_next_check_sweeps(tmp_path):
    # The bytes are written to an unnamed file; only replacing an existing file needs a
    # name for the instant between linking it and renaming it over the target.
    target = tmp_path / "plan.json"
    atomic_write(target, '{"version": 0, "pad": ""}')
    for _ in _kill_at_random([FILE_WRITER, str(target), "write"], random.Random(3), 8):
        json.loads(target.read_text())  # whole: the old or a new version
        assert all(p.name in ("plan.json",) or p.name.startswith(".plan.json.paretoswarm-") for p in tmp_path.iterdir())
    check_output_file(target)
    assert [p.name for p in tmp_path.iterdir()] == ["plan.json"]


def test_kill_9_during_atomic_path_leaves_a_recognisable_file_that_the_next_write_sweeps(tmp_path):
    target = tmp_path / "plan.json"
    atomic_write(target, '{"version": 0, "pad": ""}')
    (tmp_path / "mine.txt").write_text("the user's")
    left = set()
    for _ in _kill_at_random([FILE_WRITER, str(target), "path"], random.Random(5), 6):
        json.loads(target.read_text())
        left |= {p.name for p in tmp_path.iterdir()} - {"plan.json", "mine.txt"}
    assert left and all(name.startswith(".plan.json.paretoswarm-") for name in left)
    check_output_file(target)  # the check sweeps the dead writers' files
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.txt", "plan.json"]


def test_a_sweep_keeps_live_writers_and_foreign_files(tmp_path):
    alive = tmp_path / f".a.json.paretoswarm-{output._HOST}-{os.getpid()}-0123abcd.tmp.json"
    other_host = tmp_path / ".a.json.paretoswarm-ffffffff-999999999-0123abcd.tmp"
    look_alike = tmp_path / ".a.json.paretoswarm-notmine.tmp"
    for p in (alive, other_host, look_alike):
        p.write_text("x")
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    gone = tmp_path / f".b.json.paretoswarm-{output._HOST}-{int(dead.stdout)}-0123abcd.tmp"
    gone.write_text("x")
    link = tmp_path / f".c.paretoswarm-{output._HOST}-{int(dead.stdout)}-0123abcd.tmp"
    link.symlink_to(tmp_path / "a-target")
    (tmp_path / "a-target").mkdir()
    assert sweep(tmp_path) == [gone]
    assert alive.exists() and other_host.exists() and look_alike.exists() and (tmp_path / "a-target").is_dir()


# --- a folder of files: the old one or the new one, never a mix -----------------------------


def test_a_folder_is_replaced_whole(tmp_path):
    target = tmp_path / "out"
    with atomic_folder(target) as work:
        (work / "a.csv").write_text("A")
        (work / "sub").mkdir()
        (work / "sub" / "b.csv").write_text("A")
    with atomic_folder(target) as work:
        (work / "c.csv").write_text("B")
    assert tree(target) == {MANIFEST: (target / MANIFEST).read_text(), "c.csv": "B"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_failed_folder_write_keeps_the_old_folder(tmp_path):
    target = tmp_path / "out"
    with atomic_folder(target) as work:
        (work / "a.csv").write_text("A")
    before = tree(target)
    with pytest.raises(RuntimeError), atomic_folder(target) as work:
        (work / "a.csv").write_text("B")
        raise RuntimeError("full disk, say")
    assert tree(target) == before and sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_folder_with_the_users_files_is_refused_not_emptied(tmp_path):
    target = tmp_path / "out"
    with atomic_folder(target) as work:
        (work / "a.csv").write_text("A")
    (target / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match="it holds 'notes.txt', which paretoswarm did not write"):
        check_output_folder(target)
    with pytest.raises(OutputError, match="notes.txt"), atomic_folder(target):
        pass
    assert (target / "notes.txt").read_text() == "mine"
    for refused in (tmp_path, Path(".")):  # the user's folder, the current folder
        with pytest.raises(OutputError):
            check_output_folder(refused)


def test_an_empty_folder_or_a_missing_one_is_taken(tmp_path):
    (tmp_path / "empty").mkdir()
    for target in (tmp_path / "empty", tmp_path / "missing" / "out"):
        with atomic_folder(target) as work:
            (work / "x").write_text("1")
        assert (target / "x").read_text() == "1"


def test_a_link_as_the_target_is_refused(tmp_path):
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "out").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(OutputError, match="symbolic link"):
        check_output_folder(tmp_path / "out")


def test_a_link_planted_inside_the_folder_receives_nothing(tmp_path, capsys):
    from test_reliability import base_plan, write_plan

    plan_file = write_plan(tmp_path, base_plan())
    out = tmp_path / "out"
    assert run_cli(capsys, "export", "crazyswarm2", plan_file, "--out", out)[0] == 0
    secret = tmp_path / "secret.txt"
    secret.write_text("keep me")
    csv = next((out / "trajectories").glob("*.csv"))
    csv.unlink()
    csv.symlink_to(secret)  # planted where the export writes a file
    code, _, err = run_cli(capsys, "export", "crazyswarm2", plan_file, "--out", out)
    assert code == 0, err
    assert secret.read_text() == "keep me" and not csv.is_symlink() and csv.read_text().startswith("Duration")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    folder = out / "trajectories"
    for f in folder.iterdir():
        f.unlink()
    folder.rmdir()
    folder.symlink_to(elsewhere)  # planted where the export makes a folder: not its own, so refused
    code, _, err = run_cli(capsys, "export", "crazyswarm2", plan_file, "--out", out)
    assert code == 2 and "it holds 'trajectories'" in err and one_line(err), err
    assert list(elsewhere.iterdir()) == []


def test_the_exchange_fallback_also_replaces_the_folder(tmp_path, monkeypatch):
    monkeypatch.setattr(output, "_RENAMEAT2", None)  # another system: rename aside, rename in
    target = tmp_path / "out"
    for version in ("A", "B"):
        with atomic_folder(target) as work:
            (work / f"{version}.csv").write_text(version)
    assert set(tree(target)) == {MANIFEST, "B.csv"} and sorted(p.name for p in tmp_path.iterdir()) == ["out"]


FOLDER_WRITER = """
import os, sys
from pathlib import Path
from paretoswarm.output import atomic_folder
target, files, pad = Path(sys.argv[1]), int(sys.argv[2]), "x" * 20_000
print("ready", flush=True)
k = 0
while True:
    k += 1
    version = f"{os.getpid()}-{k}"
    with atomic_folder(target) as work:
        (work / "trajectories").mkdir()
        for i in range(files):
            (work / "trajectories" / f"r{i}.csv").write_text(f"{version}\\n{pad}")
        (work / "version.txt").write_text(version)
"""


def whole_version(target: Path, files: int) -> str:
    """The one version every file of the folder holds (fails on a mix or a missing file)."""
    versions = {(target / "version.txt").read_text()}
    csvs = list((target / "trajectories").iterdir())
    assert len(csvs) == files
    versions |= {f.read_text().split("\n", 1)[0] for f in csvs}
    assert len(versions) == 1, versions
    return versions.pop()


def test_kill_9_during_a_folder_write_leaves_the_old_or_the_new_folder_whole(tmp_path):
    """20 writers of a 200-file (4 MB) folder, each killed at a random moment (`make fuzz`
    kills an export 50 times, tests/fuzz/kill_export.py)."""
    target, files = tmp_path / "out", 200
    first = FOLDER_WRITER.replace("while True", "while k < 1")
    subprocess.run([sys.executable, "-c", first, str(target), str(files)], check=True, capture_output=True)
    seen = set()
    # A folder takes about 0.1 s to write and 0.6 s to remove the old one after it (this
    # disk discards on delete): kills land in both.
    for _ in _kill_at_random([FOLDER_WRITER, str(target), str(files)], random.Random(11), 20, longest=0.8):
        seen.add(whole_version(target, files))
        assert all(p.name == "out" or ".paretoswarm-" in p.name for p in tmp_path.iterdir())
    assert len(seen) > 1  # some writers got as far as swapping in their folder
    check_output_folder(target)  # sweeps what the killed writers left
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def _plan_with_names(names) -> dict:
    from test_reliability import _robot, base_plan

    data = base_plan()
    cells = [[(1 + t, 1) for t in range(4)], [(1 + t, 3) for t in range(4)], [(4 - t, 2) for t in range(4)]]
    data["robots"] = [_robot(name, cells[k]) for k, name in enumerate(names)]
    data["sum_of_costs"] = 3 * len(names)
    return data


def test_an_export_over_another_plans_export_leaves_none_of_its_files(tmp_path, capsys):
    from test_reliability import write_plan

    first = write_plan(tmp_path, _plan_with_names(["a", "b", "c"]), "first.json")
    second = write_plan(tmp_path, _plan_with_names(["x", "y"]), "second.json")
    out = tmp_path / "out"
    for plan_file in (first, second):
        code, _, err = run_cli(capsys, "export", "crazyswarm2", plan_file, "--out", out)
        assert code == 0, err
    assert sorted(p.name for p in (out / "trajectories").iterdir()) == ["x_0.csv", "y_0.csv"]


def test_a_failure_in_the_middle_of_an_export_keeps_the_old_export(tmp_path, capsys, monkeypatch):
    from test_reliability import write_plan

    first = write_plan(tmp_path, _plan_with_names(["a", "b", "c"]), "first.json")
    second = write_plan(tmp_path, _plan_with_names(["x", "y"]), "second.json")
    out = tmp_path / "out"
    assert run_cli(capsys, "export", "crazyswarm2", first, "--out", out)[0] == 0
    before = tree(out)
    import paretoswarm.export.flight as flight

    calls = []

    def full_disk_at_the_second_file(path, data):
        calls.append(path)
        if len(calls) == 2:
            raise OutputError(f"cannot write {path}: No space left on device")
        return atomic_write(path, data)

    monkeypatch.setattr(flight, "atomic_write", full_disk_at_the_second_file)
    code, _, err = run_cli(capsys, "export", "crazyswarm2", second, "--out", out)
    assert code == 2 and "No space left on device" in err
    assert tree(out) == before and sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["first.json", "second.json", "open.map", "out"]
    )


# --- names: one rule, and safe text on a terminal -------------------------------------------

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from paretoswarm.names import (  # noqa: E402
    MAX_NAME_LENGTH,
    describe_token,
    markup_text,
    name_problem,
    rich_text,
    terminal_text,
)

GOOD_NAMES = ["cf1", 'R&D "1"', "</script><b>x", "[/]", "[bold]x", "drone ünï 7", "🚁", "a\\b", "x" * MAX_NAME_LENGTH]
BAD_NAMES = {
    "a\x07b": "control character U+0007 at position 2",
    "a\nb": "control character U+000A",
    "\x1b[31mred": "control character U+001B at position 1",
    "abc\u202edcba": "format character U+202E at position 4",
    "\u2066x\u2069": "format character U+2066",
    "a\u200db": "format character U+200D",
    "a\u200bb": "format character U+200B",
    "a\ud800": "surrogate U+D800",
    "a\u2028b": "line separator U+2028",
    "a\u00a0b": "non-ASCII space U+00A0",
    "a\ue000": "private-use character U+E000",
    "": "is empty",
    "   ": "is blank",
    "x" * (MAX_NAME_LENGTH + 1): f"has {MAX_NAME_LENGTH + 1} characters",
}


@pytest.mark.parametrize("name", GOOD_NAMES)
def test_printable_names_follow_the_rule(name):
    assert name_problem(name) is None


@pytest.mark.parametrize(("name", "words"), BAD_NAMES.items())
def test_names_that_hide_or_act_are_refused(name, words):
    assert words in name_problem(name)


def test_a_name_that_is_not_a_string_is_refused():
    assert name_problem(7) == "must be a string, got int" and name_problem(None) == "must be a string, got NoneType"


def _plan_accepts(name: str) -> bool:
    from paretoswarm.plan import InvalidPlanError, Plan
    from test_reliability import base_plan

    data = base_plan()
    data["robots"][0]["name"] = name
    try:
        Plan.from_json(data)
    except InvalidPlanError:
        return False
    return True


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=8) | st.sampled_from(GOOD_NAMES + list(BAD_NAMES)))
def test_the_plan_reader_accepts_exactly_the_names_of_the_rule(name):
    if name in ("b", "c"):  # the base plan's other robots
        return
    assert _plan_accepts(name) == (name_problem(name) is None)


def test_the_plan_reader_names_the_problem(tmp_path, capsys):
    from test_reliability import base_plan, write_plan

    data = base_plan()
    data["robots"][0]["name"] = "evil\u202egnp.exe"
    code, _, err = run_cli(capsys, "validate", write_plan(tmp_path, data))
    assert code == 1 and "format character U+202E at position 5" in err and "\u202e" not in err and one_line(err), err


@settings(max_examples=400, deadline=None)
@given(st.text())
def test_terminal_text_holds_only_printable_characters(text):
    shown = terminal_text(text, None)
    assert shown.isprintable() or shown == ""
    if text.isprintable():
        assert shown == text  # printable text is shown as it is


@given(st.text(min_size=81))
def test_terminal_text_is_cut_to_its_bound(text):
    shown = terminal_text(text)
    assert shown.endswith("…") and len(shown.replace("…", "")) <= 79 * 10


@settings(max_examples=400, deadline=None)
@given(st.text(alphabet=st.sampled_from("[]/\\ab =#@\x07\u202e"), max_size=30) | st.text())
def test_markup_text_renders_as_the_terminal_text_in_rich(text):
    from rich.text import Text

    shown = terminal_text(text, None)
    rendered = Text.from_markup(markup_text(text, None)).plain
    trailing = len(shown) - len(shown.rstrip("\\"))
    # a trailing backslash is doubled, so that no markup after it can be escaped by it
    assert rendered == (shown + "\\" if trailing % 2 else shown)
    # followed by markup it never escapes it (no error, the style applies); its trailing
    # backslashes may then show fewer
    followed = Text.from_markup(markup_text(text, None) + "[bold]x[/bold]")
    core = shown.rstrip("\\")
    assert followed.plain.startswith(core) and followed.plain.endswith("x") and followed.spans[-1].style == "bold"
    assert set(followed.plain[len(core) : -1]) <= {"\\"}


def test_a_name_that_looks_like_markup_prints_in_a_rich_table():
    from io import StringIO

    from rich.console import Console
    from rich.table import Table

    table = Table()
    table.add_column("robot")
    for name in ("[/]", "[bold]x[/bold]", "a\x1b[2Jb"):
        table.add_row(markup_text(name))
    console = Console(file=StringIO(), width=80)
    console.print(table)
    printed = console.file.getvalue()
    assert "[/]" in printed and "[bold]x[/bold]" in printed and "\x1b[2J" not in printed and "\\x1b[2Jb" in printed
    console = Console(file=StringIO(), width=80)
    console.print(rich_text("[/]"), rich_text("a\x1b[2Jb"))
    assert console.file.getvalue() == "[/] a\\x1b[2Jb\n"


@pytest.mark.parametrize(
    ("token", "shown"),
    [("2", "'2'"), ("-1.5", "'-1.5'"), ("root:x:0:0:root:/root:/bin/bash", "text of 31 characters"), ("a", None)],
)
def test_describe_token_quotes_only_short_numbers(token, shown):
    assert describe_token(token) == (shown or "text of 1 character")


# --- readers: versions, and no file content in messages --------------------------------------

SECRET = "api_key: s3cr3t-t0ken\npassword=hunter2\n"


@pytest.mark.parametrize("name", ["secret.map", "secret.3dmap"])
def test_a_file_that_is_not_a_map_is_never_echoed(tmp_path, capsys, name):
    for text in (SECRET, "type " + SECRET, "type octile\n" + SECRET, "0,0,1\n1,s3cr3t,1\n", "voxel " + SECRET):
        (tmp_path / name).write_text(text)
        code, _, err = run_cli(capsys, "info", tmp_path / name)
        assert code == 2 and one_line(err), err
        for secret in ("s3cr3t", "hunter2", "api_key", "password"):
            assert secret not in err, err


def test_the_passwd_file_as_a_map_shows_none_of_it(capsys):
    passwd = Path("/etc/passwd")
    if not passwd.is_file():
        pytest.skip("no /etc/passwd")
    code, _, err = run_cli(capsys, "info", passwd)
    first = passwd.read_text().splitlines()[0]
    assert code == 2 and first not in err and first.split(":")[0] + ":" not in err and one_line(err), err


@pytest.mark.parametrize(
    ("first", "ok"),
    [("version 1", True), ("version 1.0", True), ("version 2", False), ("version 1 extra", False), ("version", False)],
)
def test_only_movingai_scenario_versions_are_read(tmp_path, first, ok):
    from paretoswarm.errors import FormatError
    from paretoswarm.formats import read_3dscen, read_movingai_map, read_movingai_scen

    world = read_movingai_map(FIXTURES / "tiny-movingai.map")
    scen = (FIXTURES / "tiny.scen").read_text().split("\n", 1)[1]
    (tmp_path / "a.scen").write_text(f"{first}\n{scen}")
    scen3d = (FIXTURES / "tiny.3dscen").read_text().split("\n", 1)[1]
    (tmp_path / "a.3dscen").write_text(f"{first}\n{scen3d}")
    for read in (lambda: read_movingai_scen(tmp_path / "a.scen", world), lambda: read_3dscen(tmp_path / "a.3dscen")):
        if ok:
            read()
        else:
            with pytest.raises(
                FormatError, match="is not one paretoswarm reads|'version 1' first line|version line"
            ) as e:
                read()
            assert e.value.line == 1


def test_a_version_2_scen_does_not_plan(tmp_path, capsys):
    scen = (FIXTURES / "tiny.scen").read_text().replace("version 1", "version 2", 1)
    (tmp_path / "a.scen").write_text(scen)
    code, _, err = run_cli(
        capsys, "plan", "--map", FIXTURES / "tiny-movingai.map", "--scen", tmp_path / "a.scen", "--agents", "1",
        "-o", tmp_path / "p.json",
    )  # fmt: skip
    assert code == 2 and "scenario version '2' is not one paretoswarm reads" in err and one_line(err), err
    assert not (tmp_path / "p.json").exists()


# --- bounded YAML ---------------------------------------------------------------------------

from paretoswarm.errors import FormatError  # noqa: E402
from paretoswarm.formats.yaml_bounded import load_yaml  # noqa: E402


def scenario_text(robots: int) -> str:
    rows = (f"  - {{name: r{i}, start: [{i % 100}, {i // 100}, 0], goal: [0, 0, 0]}}\n" for i in range(robots))
    return "map: m.map\nrobots:\n" + "".join(rows)


def test_a_scenario_of_100000_robots_is_refused_at_the_first_robot_too_many():
    with pytest.raises(FormatError) as e:
        load_yaml(scenario_text(100_000), "s.yaml")
    assert e.value.line == 10_003 and "more than 10,000 items" in str(e.value)


def test_the_robot_limit_itself_is_read():
    data, _ = load_yaml(scenario_text(10_000), "s.yaml")
    assert len(data["robots"]) == 10_000


@pytest.mark.parametrize("levels", [9, 21])
def test_alias_bombs_are_refused_before_they_expand(levels):
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * 10)}]" for k in range(1, levels)]
    with pytest.raises(FormatError, match="more than 1,000,000 values") as e:
        load_yaml("\n".join(lines) + "\n", "bomb.yaml")
    assert e.value.line == 6  # where the count passes a million: 10**6 at level 5


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("a: &a [1, *a]\n", 1, "the alias *a is inside what it names"),
        ("map: m\nrobots: " + "[" * 40 + "]" * 40 + "\n", 2, "nested more than 32 levels deep"),
        ("a: 1\n---\nb: 2\n", 2, "another document"),
        ("a: *nothing\n", 1, "undefined alias"),
        ("a: !!python/object/apply:os.system [ls]\n", 1, "could not determine a constructor"),
    ],
)
def test_hostile_yaml_is_one_line_with_its_line(text, line, words):
    with pytest.raises(FormatError) as e:
        load_yaml(text, "h.yaml")
    assert e.value.line == line and words in str(e.value)


_scalars = st.one_of(st.integers(-5, 5), st.booleans(), st.none(), st.text(alphabet="abc xyz-_", max_size=5))
_documents = st.recursive(
    _scalars,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(alphabet="abcxyz", max_size=4), inner),
    max_leaves=25,
)


@settings(max_examples=200, deadline=None, suppress_health_check=list(HealthCheck))
@given(_documents, st.booleans())
def test_bounded_yaml_reads_what_safe_load_reads_with_the_same_lines(document, flow):
    import yaml
    from paretoswarm.formats.scenario_yaml import _line_of

    text = yaml.safe_dump({"doc": document}, default_flow_style=flow)
    data, root = load_yaml(text, "d.yaml")
    assert data == yaml.safe_load(text)
    reference = yaml.compose(text)
    keys = range(len(document)) if isinstance(document, list) else document if isinstance(document, dict) else []
    paths = [("doc",)] + [("doc", k) for k in keys]
    for path in paths:
        assert _line_of(root, path) == _line_of(reference, path)


# --- the page server: the page, nothing else ------------------------------------------------

import http.client  # noqa: E402
import socket  # noqa: E402
import threading  # noqa: E402
from contextlib import contextmanager  # noqa: E402

from paretoswarm.viz import serve  # noqa: E402

PAGE = b"<!DOCTYPE html><html><body>the viewer</body></html>"


@contextmanager
def serving(folder: Path, log=None):
    """The page server of ``folder/viewer.html`` (beside a secret) in a thread: (host, port)."""
    (folder / "viewer.html").write_bytes(PAGE)
    (folder / "secret.txt").write_text("TOP SECRET")
    (folder / "link.html").symlink_to(folder / "secret.txt")
    (folder / "sub").mkdir()
    (folder / "sub" / "secret.txt").write_text("TOP SECRET")
    stop, ready = threading.Event(), []
    thread = threading.Thread(target=serve.serve_page, args=(folder / "viewer.html", 0, ready.append, stop, log))
    thread.start()
    try:
        for _ in range(200):
            if ready:
                break
            time.sleep(0.02)
        url = ready[0]
        assert url.startswith("http://127.0.0.1:") and url.endswith("/viewer.html")
        yield "127.0.0.1", int(url.split(":")[2].split("/")[0])
    finally:
        stop.set()
        thread.join(10)
    assert not thread.is_alive()


def get(port: int, path: str, method: str = "GET", host: str | None = None) -> tuple[int, bytes]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        conn.putrequest(method, path, skip_host=host is not None)
        if host is not None:
            conn.putheader("Host", host)
        conn.endheaders()
        answer = conn.getresponse()
        return answer.status, answer.read()
    finally:
        conn.close()


def raw(port: int, request: bytes) -> bytes:
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(request)
        chunks = []
        while chunk := s.recv(65536):
            chunks.append(chunk)
    return b"".join(chunks)


def test_the_server_serves_the_page(tmp_path):
    with serving(tmp_path) as (_, port):
        for path in ("/", "/viewer.html", "/viewer.html?t=3"):
            assert get(port, path) == (200, PAGE)
        assert get(port, "/viewer.html", "HEAD") == (200, b"")


TRICKS = [
    "/secret.txt",
    "/../secret.txt",
    "/%2e%2e/secret.txt",
    "/..%2fsecret.txt",
    "/viewer.html/../secret.txt",
    "//secret.txt",
    "/./secret.txt",
    "/%2fsecret.txt",
    "/sub/",
    "/sub/secret.txt",
    "/sub",
    "/link.html",
    "/viewer.html/",
    "/VIEWER.HTML",
    "/viewer.html%00",
    "/" + str(Path("/etc/passwd")),
]


@pytest.mark.parametrize("path", TRICKS)
def test_the_server_serves_no_other_path(tmp_path, path):
    with serving(tmp_path) as (_, port):
        status, body = get(port, path)
        assert status == 404 and b"SECRET" not in body and b"<a href" not in body


def test_the_server_answers_only_get_and_head(tmp_path):
    with serving(tmp_path) as (_, port):
        for method in ("POST", "PUT", "DELETE", "OPTIONS"):
            status, body = get(port, "/viewer.html", method)
            assert status == 501 and b"the viewer" not in body


def test_the_server_refuses_another_host_name(tmp_path):
    with serving(tmp_path) as (_, port):
        assert get(port, "/viewer.html", host="attacker.example:80")[0] == 421
        assert get(port, "/viewer.html", host=f"localhost:{port}") == (200, PAGE)


def test_the_server_keeps_the_page_it_started_with(tmp_path):
    with serving(tmp_path) as (_, port):
        page = tmp_path / "viewer.html"
        page.unlink()
        page.symlink_to(tmp_path / "secret.txt")
        assert get(port, "/viewer.html") == (200, PAGE)


def test_the_server_logs_requests_escaped(tmp_path):
    lines = []
    with serving(tmp_path, log=lines.append) as (_, port):
        raw(port, b"GET /\x1b[2J\x07x HTTP/1.0\r\nHost: 127.0.0.1:%d\r\n\r\n" % port)
    assert lines and all(line.isprintable() for line in lines) and any("\\x1b" in line for line in lines)


def test_a_silent_client_is_dropped(tmp_path, monkeypatch):
    monkeypatch.setattr(serve, "CONNECTION_SECONDS", 0.5)
    with serving(tmp_path) as (_, port), socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(b"GET /viewer.html HTTP/1.1\r\n")  # and never the end of the request
        assert s.recv(100) == b""  # the server closed the connection
        assert get(port, "/viewer.html") == (200, PAGE)  # and still serves others


def test_a_port_in_use_is_one_line(tmp_path):
    (tmp_path / "viewer.html").write_bytes(PAGE)
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        with pytest.raises(serve.InvalidInputError, match="cannot serve on 127.0.0.1"):
            serve.serve_page(tmp_path / "viewer.html", taken.getsockname()[1])


# --- view at size ---------------------------------------------------------------------------

sys.path.insert(0, str(Path(__file__).parent / "fuzz"))
from sizes import write_big_plan  # noqa: E402


def _load(path):
    from paretoswarm.formats import load_map
    from paretoswarm.plan import Plan

    plan = Plan.load(path)
    return plan, load_map(plan.map).blocked


def test_the_viewer_writes_no_frame_per_step(tmp_path, monkeypatch):
    import plotly.graph_objects as go
    from paretoswarm.viz import write_viewer

    def no_frames(*args, **kwargs):
        raise AssertionError("a frame per step is made in the page, not in Python")

    monkeypatch.setattr(go, "Frame", no_frames)
    plan, blocked = _load(write_big_plan(tmp_path, 60, 30))
    assert "planFrames(scene" in write_viewer(plan, blocked, tmp_path / "v.html").read_text()


def test_a_large_fleet_is_one_trace_with_every_robot_named(tmp_path):
    from paretoswarm.viz.viewer import SEPARATE_TRACES, plan_figure

    (tmp_path / "large").mkdir()
    (tmp_path / "small").mkdir()
    plan, blocked = _load(write_big_plan(tmp_path / "large", SEPARATE_TRACES + 1, 5))
    fig, _ = plan_figure(plan, blocked)
    assert len(fig.data) == 2 and fig.data[1].meta == "all robots"
    assert list(fig.data[1].hovertext) == [r.name for r in plan.robots]
    small, blocked = _load(write_big_plan(tmp_path / "small", 3, 5))
    assert len(plan_figure(small, blocked)[0].data) == 4  # a trace each: the legend hides or isolates one


@pytest.mark.parametrize("coordinate", [5, 40_000])
def test_the_page_holds_the_cells_it_shows(tmp_path, coordinate):
    import base64

    import numpy as np
    from paretoswarm.viz.page import cells_base64, cells_bits

    cells = np.array([[[0, 1, 0], [coordinate, -2, 3]]], dtype=np.int32)
    bits = cells_bits(cells)
    assert bits == (16 if coordinate < 1 << 15 else 32)
    raw = np.frombuffer(base64.b64decode(cells_base64(cells)), dtype="<i2" if bits == 16 else "<i4")
    assert raw.reshape(cells.shape).tolist() == cells.tolist()


def test_the_table_counts_agree_with_the_plans_own():
    import dataclasses

    import paretoswarm as ps
    from paretoswarm.examples import example_path
    from paretoswarm.viz.viewer import plan_cells, robot_counts

    plan = ps.plan(ps.load_scenario(example_path("doughnut.yaml")))
    assert any(r.waits for r in plan.robots)  # the case worth checking
    waits, moves = robot_counts([r.arrival for r in plan.robots], plan_cells(plan))
    assert waits.tolist() == [r.waits for r in plan.robots]
    pathless = [dataclasses.replace(r, path=None, path_index=None) for r in plan.robots]
    assert moves.tolist() == [r.length for r in pathless]


def test_view_refuses_a_file_too_large_before_reading_it(tmp_path, capsys):
    from paretoswarm.limits import MAX_VIEW_BYTES
    from paretoswarm.viz.viewer import check_view_file

    path = tmp_path / "huge.json"
    with path.open("wb") as f:
        f.truncate(MAX_VIEW_BYTES + 1)  # sparse: reading it would take a while
    with pytest.raises(FormatError, match="more than the limit of 64.0 MB"):
        check_view_file(path)


def test_view_counts_the_robot_steps_of_a_large_file_and_refuses_too_many(tmp_path, monkeypatch):
    from paretoswarm.errors import InvalidInputError
    from paretoswarm.viz import viewer

    path = write_big_plan(tmp_path, 20, 500)
    monkeypatch.setattr(viewer, "VIEW_COUNT_BYTES", 1000)
    monkeypatch.setattr(viewer, "MAX_VIEW_STEPS", 9_999)
    with pytest.raises(InvalidInputError, match="its 20 robots take 10,000 robot-steps, more than the 9,999"):
        viewer.check_view_file(path)
    monkeypatch.setattr(viewer, "MAX_VIEW_STEPS", 10_000)
    assert viewer.check_view_file(path) == path
    plan, _ = _load(path)
    monkeypatch.setattr(viewer, "MAX_VIEW_STEPS", 9_999)
    with pytest.raises(InvalidInputError, match="10,000 robot-steps"):
        viewer.plan_cells(plan)  # the same limit on a plan already read


# --- validate: compact reading, refusals, plain messages ------------------------------------

from paretoswarm.formats.plan_check import validate_file  # noqa: E402
from paretoswarm.plan import InvalidPlanError, Plan  # noqa: E402
from paretoswarm.validate import validate_plan  # noqa: E402


def validate_outcome(path: Path) -> list[str]:
    """What `validate_file` says of ``path``: its problems, or the one line of its refusal."""
    try:
        return validate_file(path).problems
    except FormatError as e:
        return [str(e)]


def _corruption_text(name: str) -> str:
    from test_reliability import CORRUPTIONS, base_plan

    change, _ = CORRUPTIONS[name]
    data = base_plan()
    change(data)
    return json.dumps(data).replace('"__NaN__"', "NaN").replace('"__INF__"', "1e999")


def _corruptions():
    from test_reliability import CORRUPTIONS

    return sorted(CORRUPTIONS)


@pytest.mark.parametrize("name", _corruptions())
def test_the_file_validator_rejects_every_corruption_with_its_reason(tmp_path, name):
    from test_reliability import CORRUPTIONS, write_plan

    found = validate_outcome(write_plan(tmp_path, _corruption_text(name)))
    words = CORRUPTIONS[name][1]
    assert found and any(words in line for line in found), found
    assert not any("np." in line for line in found), found  # plain integers, never np.int64(4)


def test_the_file_validator_passes_the_valid_plans(tmp_path):
    from test_reliability import base_plan, write_plan

    report = validate_file(write_plan(tmp_path, base_plan()))
    assert (report.problems, report.robots, report.makespan, report.format) == ([], 3, 3, "paretoswarm.plan/2")


def test_a_plan_without_robots_is_refused(tmp_path):
    from test_reliability import base_plan, write_plan

    data = base_plan()
    data.update(robots=[], makespan=0, sum_of_costs=0, lower_bound=0)
    del data["lower_bound_sum"], data["lower_bound_makespan"]
    nothing = ["the plan has no robots: there is nothing to validate"]
    assert validate_file(write_plan(tmp_path, data)).problems == nothing
    assert validate_plan(Plan.from_json(data, header_only=True), np.zeros((6, 5, 1), dtype=bool)) == nothing
    with pytest.raises(InvalidPlanError, match="has no robots"):
        Plan.from_json(data)  # nor does any command read it


def test_a_plan_2_whose_digest_was_deleted_is_refused_and_a_plan_1_is_noted(tmp_path):
    from test_reliability import base_plan, write_plan

    data = base_plan()
    del data["map_sha256"]
    (problem,) = validate_file(write_plan(tmp_path, data)).problems
    assert "map_sha256 is missing" in problem
    data["format"] = "paretoswarm.plan/1"
    for key in ("lower_bound_sum", "lower_bound_makespan"):
        del data[key]
    report = validate_file(write_plan(tmp_path, data))
    assert report.problems == [] and "records no map digest" in report.notes[0]


def test_messages_print_plain_integers(tmp_path):
    from test_reliability import base_plan, write_plan

    data = base_plan()
    data["robots"][0]["schedule"][1] = [1, 7, 0]  # outside the 6 x 5 map
    (problem,) = validate_file(write_plan(tmp_path, data)).problems
    assert problem == "robot 'a': at t=1 cell (1, 7, 0) is outside the map (6, 5, 1)"


import numpy as np  # noqa: E402

_cells_2d = st.tuples(st.integers(0, 5), st.integers(0, 4)).map(lambda c: [c[0], c[1], 0])


@st.composite
def edited_plans(draw):
    """The base plan with random edits: cells, arrivals, costs, names, a path dropped."""
    from test_reliability import base_plan

    data = base_plan()
    robots = data["robots"]
    for _ in range(draw(st.integers(0, 4))):
        r = draw(st.sampled_from(robots))
        kind = draw(st.sampled_from(["cell", "arrival", "makespan", "path", "wait", "collision"]))
        if kind == "cell":
            r["schedule"][draw(st.integers(0, len(r["schedule"]) - 1))] = draw(_cells_2d)
        elif kind == "arrival":
            r["arrival"] = draw(st.integers(0, 6))
        elif kind == "makespan":
            data["sum_of_costs"] = draw(st.integers(0, 12))
        elif kind == "path":
            r.pop("path", None), r.pop("path_index", None)
        elif kind == "wait":
            for other in robots:
                other["schedule"].append(other["schedule"][-1])
            data["makespan"] += 1
        else:
            data["collision"] = draw(st.sampled_from(["cell", "strict"]))
    return data


@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(edited_plans(), st.integers(1, 7))
def test_the_file_validator_agrees_with_the_plan_validator_window_by_window(data, window):
    import tempfile

    from paretoswarm import validate
    from paretoswarm.formats import load_map
    from paretoswarm.plan import map_digest
    from test_reliability import write_plan

    with tempfile.TemporaryDirectory() as tmp:
        path = write_plan(Path(tmp), data)
        try:
            plan = Plan.load(path)
        except InvalidPlanError as e:
            assert validate_outcome(path) == [str(e)]
            return
        expected = validate_plan(plan, load_map(plan.map).blocked, map_digest(plan.map))
        assert validate_outcome(path) == expected
        old = validate.CHUNK_CELLS
        validate.CHUNK_CELLS = window  # windows of a few robot-steps: every window edge is crossed
        try:
            assert validate_outcome(path) == expected
            assert validate_plan(plan, load_map(plan.map).blocked, map_digest(plan.map)) == expected
        finally:
            validate.CHUNK_CELLS = old


def test_a_large_plan_is_validated_in_compact_memory(tmp_path):
    """1,000,000 cells: the file and its text, 12 bytes a cell and one window of the checks,
    not Python's 180 bytes a cell (Plan.load)."""
    import tracemalloc

    from paretoswarm.validate import CHUNK_CELLS

    path = write_big_plan(tmp_path, 100, 10_000)
    tracemalloc.start()
    report = validate_file(path)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert report.problems == [] and report.robots == 100
    assert peak < path.stat().st_size * 2 + 12 * 1_000_000 + 150 * CHUNK_CELLS, peak


@pytest.mark.parametrize("make", ["check", "atomic_write", "atomic_path", "check_folder", "atomic_folder", "check_dir"])
def test_a_name_too_long_is_one_output_error(tmp_path, make):
    target = tmp_path / ("n" * 300 + ".json")
    with pytest.raises(OutputError, match="File name too long"):
        if make == "check":
            check_output_file(target)
        elif make == "atomic_write":
            atomic_write(target, "x")
        elif make == "atomic_path":
            with atomic_path(target):
                pass
        elif make == "check_folder":
            check_output_folder(target)
        elif make == "check_dir":
            check_output_dir(target / "x")
        else:
            with atomic_folder(target):
                pass
    assert list(tmp_path.iterdir()) == []
