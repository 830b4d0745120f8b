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
from paretoswarm import cli, output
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


def run_cli(capsys, *args) -> tuple[int, str, str]:
    """The command line in this process: (exit code, stdout, stderr)."""
    with pytest.raises(SystemExit) as done:
        cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    code = done.value.code
    return (0 if code is None else code), out, err


def one_line(err: str) -> bool:
    return "Traceback" not in err and len(err.strip().splitlines()) == 1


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
def test_kill_9_during_atomic_write_leaves_no_temporary_file(tmp_path):
    target = tmp_path / "plan.json"
    atomic_write(target, '{"version": 0, "pad": ""}')
    for _ in _kill_at_random([FILE_WRITER, str(target), "write"], random.Random(3), 8):
        json.loads(target.read_text())  # whole: the old or a new version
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
    """50 writers of a 200-file (4 MB) folder, each killed at a random moment."""
    target, files = tmp_path / "out", 200
    first = FOLDER_WRITER.replace("while True", "while k < 1")
    subprocess.run([sys.executable, "-c", first, str(target), str(files)], check=True, capture_output=True)
    seen = set()
    # A folder takes about 0.1 s to write and 0.6 s to remove the old one after it (this
    # disk discards on delete): kills land in both.
    for _ in _kill_at_random([FOLDER_WRITER, str(target), str(files)], random.Random(11), 50, longest=1.0):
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
