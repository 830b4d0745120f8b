"""``kill -9`` of ``paretoswarm export crazyswarm2`` at random moments, into a folder that
holds another plan's export: after every kill the folder must be the old export or the new
one, whole (`paretoswarm.output.atomic_folder` swaps it as a unit), and the next export
must leave no temporary file of the killed one behind.

Every other kill falls in the tens of milliseconds in which the new folder is written (it
waits for the temporary folder to appear beside the target), the others at any moment of the
export.

Usage (``make fuzz`` runs it through ``fuzz_cli.py``)::

    python tests/fuzz/kill_export.py [--tries 50] [--seed 0] [--report FILE]

Exits 1 when a folder was neither (or mixed), or a temporary file survived the next run.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import random
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[2] / "python" / "paretoswarm" / "examples"
SCENARIOS = Path(__file__).resolve().parents[2] / "bench" / "scenarios"


def cli(*args) -> list[str]:
    return [sys.executable, "-m", "paretoswarm.cli", *map(str, args)]


def tree(folder: Path) -> dict[str, str] | None:
    """Every file below ``folder``: its digest (None for a missing folder)."""
    if not folder.is_dir():
        return None
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def prepare(root: Path) -> tuple[Path, dict, dict, float]:
    """Two plans' exports: (the new plan, the old export's tree, the new one's, seconds an
    export takes)."""
    for scenario, name in ((EXAMPLES / "doughnut.yaml", "new"), (SCENARIOS / "oval20-4-drones.yaml", "old")):
        subprocess.run(cli("plan", scenario, "-o", root / f"{name}.json", "-q"), check=True)
    subprocess.run(cli("export", "crazyswarm2", root / "old.json", "--out", root / "old-export", "-q"), check=True)
    started = time.perf_counter()
    subprocess.run(cli("export", "crazyswarm2", root / "new.json", "--out", root / "new-export", "-q"), check=True)
    took = time.perf_counter() - started
    return root / "new.json", tree(root / "old-export"), tree(root / "new-export"), took


def _beside(target: Path) -> bool:
    """Whether anything but ``target`` is in its folder (the export's temporary folder)."""
    return any(p.name != target.name for p in target.parent.iterdir())


def one_try(root: Path, plan: Path, old: dict, new: dict, delay: float, in_writing: bool) -> tuple[str, bool]:
    """Kill an export of ``plan`` into a folder holding ``old`` after ``delay`` seconds
    (``in_writing``: after ``delay`` seconds counted from the moment its temporary folder
    appears beside the target, watched every millisecond: the folder is written in tens of
    milliseconds, after a second of start-up and work, so a delay from the start would
    seldom fall in it); what the folder then is (old, new or mixed), and whether the kill
    came while the new folder was being written (its temporary folder was there beside it)."""
    target = root / "target" / "out"
    shutil.rmtree(target.parent, ignore_errors=True)
    target.parent.mkdir()
    shutil.copytree(root / "old-export", target)
    proc = subprocess.Popen(cli("export", "crazyswarm2", plan, "--out", target, "-q"))
    while in_writing and proc.poll() is None and not _beside(target):
        time.sleep(0.001)
    time.sleep(delay)
    proc.kill()
    proc.wait()
    found = tree(target)
    mid_write = _beside(target)
    return ("old" if found == old else "new" if found == new else "mixed"), mid_write


def leftovers_after_next_run(root: Path, plan: Path) -> list[str]:
    """After the last kill, another export into the same folder; what else is beside it."""
    target = root / "target" / "out"
    subprocess.run(cli("export", "crazyswarm2", plan, "--out", target, "-q"), check=True)
    return sorted(p.name for p in target.parent.iterdir() if p.name != "out")


def run(tries: int, seed: int) -> dict:
    rng = random.Random(seed)
    with tempfile.TemporaryDirectory(prefix="paretoswarm-kill-export-") as tmp:
        root = Path(tmp)
        plan, old, new, took = prepare(root)
        outcomes = Counter()
        stray = []
        mid_write = 0
        for k in range(tries):
            # every other kill while the new folder is written, the others at any moment
            in_writing = k % 2 == 1
            delay = rng.uniform(0.0, 0.05) if in_writing else rng.uniform(0.0, 1.2 * took)
            found, during = one_try(root, plan, old, new, delay, in_writing)
            outcomes[found] += 1
            mid_write += during
            stray += leftovers_after_next_run(root, plan)
    return {"tries": tries, "export_s": round(took, 2), **{k: outcomes[k] for k in ("old", "new", "mixed")},
            "killed_while_writing": mid_write, "leftovers_after_next_run": len(stray)}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tries", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--report", type=Path)
    options = parser.parse_args(argv)
    result = run(options.tries, options.seed)
    print(f"kill -9 export: {result}")
    if options.report:
        options.report.parent.mkdir(parents=True, exist_ok=True)
        options.report.write_text(json.dumps(result, indent=1) + "\n")
    return 1 if result["mixed"] or result["leftovers_after_next_run"] else 0


if __name__ == "__main__":
    sys.exit(main())
