"""Hostile and careless use of the ``paretoswarm`` command line, every command, each run in
its own subprocess: robot names (markup, control characters, bidi, very long, path-like),
option values (huge integers, negative counts, odd floats), output targets (links, full file
systems, missing parents, files where folders are expected, virtual file systems), and plans
edited by hand (a schedule cut short, a step off the path) read by every command.

Each run is judged by what a user would see:

- ``traceback``: a Python traceback instead of one line (where: the deepest frame of the
  package, so that a failure of cli.py is told apart from one of the modules below it);
- ``hang``: no exit within the time limit;
- ``invalid plan``: ``plan`` wrote a plan that ``validate`` rejects;
- ``raw control``: a control or bidi character reached the terminal unescaped;
- ``through a link``: a file outside the output location (behind a planted link) changed;
- ``exit N``: an exit code that is not 0, 1, 2, 3 or 130.

Usage (``make fuzz`` runs the full set; ``--fast`` is the sample a pytest test runs)::

    python tests/fuzz/fuzz_cli.py [--fast] [--jobs N] [--timeout S] [--report FILE] [--results FILE]

The full set also runs `kill_export` (``kill -9`` of ``export`` at random moments, 50 tries);
``--results`` writes the counts (bench/results/fuzz_cli.json in ``make fuzz``'s run).

It exits 1 on any failure (the report still tells the files being restructured,
`RESTRUCTURED`, from the others), 0 otherwise.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
#: Where the full set's counts go, for the docs to quote.
RESULTS = Path(__file__).resolve().parents[2] / "bench" / "results" / "fuzz_cli.json"

NAMES = {
    "markup": "[/]",
    "markup-style": "[bold red]r[/bold red]",
    "bell": "r\x07",
    "escape": "r\x1b[2J",
    "newline": "r\nEVIL: injected",
    "bidi": "evil\u202egnp.exe",
    "isolate": "\u2066x\u2069",
    "zero-width": "r\u200d1",
    "long": "r" * 5000,
    "limit": "x" * 200,
    "path": "../../escape",
    "absolute": "/etc/passwd",
    "device": "CON",
    "blank": "   ",
    "html": "</script><b>x",
    "quote": "r'\"1",
    # tried again on names not seen before: Rich links, format strings, C1 controls (a CSI a
    # terminal acts on), separators, invisible format characters, tags, shell and Windows paths
    "markup-link": "[link=file:///etc/passwd]x[/link]",
    "format": "{0}%s%n{name!r}",
    "csi": "r\x9b2J",
    "nel": "r\x85x",
    "line-separator": "r\u2028x",
    "byte-order-mark": "\ufeffr",
    "soft-hyphen": "r\u00adx",
    "right-to-left-mark": "r\u200fx",
    "arabic-letter-mark": "r\u061cx",
    "tag": "r\U000e0041",
    "emoji": "robot\U0001f916",
    "combining": "e\u0301",
    "dots": "..",
    "option-like": "--help",
    "shell": "$(touch /tmp/paretoswarm-pwned)",
    "windows-path": "..\\..\\x",
}
NUMBERS = ["99999999999999999999999", "-1", "0", "nan", "inf", "-inf", "1e309", "0x10", "", "1_0", "5.5", "-0"]
# tried again on values not seen before: a subnormal, a hex float, Arabic-Indic digits (int()
# reads them), surrounding space, a 400-digit number, just below the 64-bit range
NUMBERS += ["1e-320", "0x1p3", "\u0661\u0662", " 5 ", "9" * 400, "-9223372036854775809"]
#: Plans edited the way a careless hand would (each still JSON, each read by every command
#: that reads a plan): a schedule cut short, a step off the robot's path and the map, two
#: robots on one schedule, a goal moved, a makespan too small, a wrong digest.
PLAN_EDITS = {
    "short-schedule": lambda d: d["robots"][0]["schedule"].pop(),
    "off-the-path": lambda d: d["robots"][0]["schedule"].__setitem__(1, [50, 50, 0]),
    "same-schedule": lambda d: d["robots"][1].update(schedule=d["robots"][0]["schedule"]),
    "goal-moved": lambda d: d["robots"][0].update(goal=[0, 0, 0]),
    "makespan-short": lambda d: d.update(makespan=d["makespan"] - 1),
    "digest-upper": lambda d: d.update(map_sha256=d["map_sha256"].upper()),
}
OUTPUT_KINDS = [
    "missing-parents",
    "file-as-parent",
    "folder",
    "dev-full",
    "proc",
    "link-to-file",
    "link-to-folder",
    "dangling-link",
    "control-name",
    "long-name",
    "empty",
    # tried again on targets not seen before
    "fifo",
    "trailing-slash",
    "sys",
    "parent-dir",
    "upper-suffix",
]
OK_CODES = {0, 1, 2, 3, 130}
_RAW = re.compile(
    "[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069\u200b-\u200f\u061c\u2028\u2029\ufeff"
    "\U000e0000-\U000e007f]"
)


@dataclass
class Case:
    command: str
    args: list[str]
    family: str
    #: a plan written by the run, to validate
    plan_out: str | None = None
    #: a file behind a planted link that must not change
    guarded: str | None = None


@dataclass
class Outcome:
    command: str
    family: str
    args: list[str]
    code: int | None
    kinds: list[str] = field(default_factory=list)
    where: str = ""
    cause: str = ""


# --- the workspace: maps, scenarios and plans with hostile names ----------------------------


def _scenario(folder: Path, name: str, file: str) -> Path:
    import yaml

    robots = [
        {"name": name, "start": [1, 1, 0], "goal": [3, 2, 0]},
        {"name": "r2", "start": [3, 1, 1], "goal": [1, 1, 1]},
    ]
    path = folder / file
    path.write_text(yaml.safe_dump({"map": "tiny.map", "robots": robots}, allow_unicode=True))
    return path


def _plan_with_name(folder: Path, base: dict, name: str, file: str) -> Path:
    data = json.loads(json.dumps(base))
    data["robots"][0]["name"] = name
    path = folder / file
    path.write_text(json.dumps(data))
    return path


def _edited_plan(folder: Path, base: dict, edit, file: str) -> Path:
    data = json.loads(json.dumps(base))
    edit(data)
    path = folder / file
    path.write_text(json.dumps(data))
    return path


class Workspace:
    """A folder with the fixture maps, a scenario and a plan per hostile name, a valid plan
    and front, and the targets of every output kind."""

    def __init__(self, root: Path):
        self.root = root
        for name in ("tiny.map", "tiny-movingai.map", "tiny.scen", "tiny.3dmap", "tiny.3dscen"):
            shutil.copy(FIXTURES / name, root / name)
        self.scenario = _scenario(root, "r1", "s.yaml")
        self.plan = root / "plan.json"
        self.front = root / "front.json"
        run = [sys.executable, "-m", "paretoswarm.cli", "-q"]
        subprocess.run([*run, "plan", str(self.scenario), "-o", str(self.plan)], check=True, timeout=300)
        subprocess.run([*run, "pareto", str(self.scenario), "-o", str(self.front)], check=True, timeout=300)
        base = json.loads(self.plan.read_text())
        self.named_scenarios = {k: _scenario(root, n, f"s-{k}.yaml") for k, n in NAMES.items()}
        self.named_plans = {k: _plan_with_name(root, base, n, f"p-{k}.json") for k, n in NAMES.items()}
        self.edited_plans = {k: _edited_plan(root, base, edit, f"e-{k}.json") for k, edit in PLAN_EDITS.items()}
        (root / "a-file").write_text("a file, not a folder")
        (root / "elsewhere").mkdir()
        (root / "elsewhere" / "precious.txt").write_text("do not touch")
        self.spec = root / "spec.yaml"
        self.spec.write_text("name: x\ninstances: []\n")

    def target(self, kind: str, suffix: str, k: int) -> tuple[str, str | None]:
        """An output target of ``kind`` (a file name ending in ``suffix``, or a folder for
        an empty suffix): (path, a file that must not change, if any)."""
        base = self.root / f"out-{k}"
        leaf = f"result{suffix}" if suffix else "result"
        if kind == "missing-parents":
            return str(base / "a" / "b" / leaf), None
        if kind == "file-as-parent":
            return str(self.root / "a-file" / leaf), None
        if kind == "folder":
            base.mkdir(exist_ok=True)
            return str(base), None
        if kind == "dev-full":
            return "/dev/full", None
        if kind == "proc":
            return f"/proc/paretoswarm-fuzz{suffix}", None
        if kind == "link-to-file":
            link = self.root / f"link-{k}{suffix}"
            link.symlink_to(self.root / "elsewhere" / "precious.txt")
            return str(link), str(self.root / "elsewhere" / "precious.txt")
        if kind == "link-to-folder":
            link = self.root / f"linkdir-{k}"
            link.symlink_to(self.root / "elsewhere")
            return str(link / leaf) if suffix else str(link), str(self.root / "elsewhere" / "precious.txt")
        if kind == "dangling-link":
            link = self.root / f"dangling-{k}{suffix}"
            link.symlink_to(self.root / "nowhere" / "x")
            return str(link), None
        if kind == "control-name":
            return str(self.root / f"out\x1b[31m-{k}{suffix}"), None
        if kind == "long-name":
            return str(self.root / ("n" * 300 + suffix)), None
        if kind == "fifo":  # writing into a named pipe nobody reads would block for ever
            fifo = self.root / f"fifo-{k}{suffix}"
            os.mkfifo(fifo)
            return str(fifo), None
        if kind == "trailing-slash":
            return str(self.root / f"slash-{k}{suffix}") + "/", None
        if kind == "sys":
            return f"/sys/paretoswarm-fuzz{suffix}", None
        if kind == "parent-dir":
            return "..", None
        if kind == "upper-suffix":
            return str(self.root / f"upper-{k}{suffix.upper()}"), None
        return "", None


# --- the cases ------------------------------------------------------------------------------

#: Commands that write, with the option naming the output and its suffix ("" a folder).
OUTPUTS = [
    ("plan", ["{scenario}"], "-o", ".json"),
    ("paths", ["{scenario}"], "-o", ".json"),
    ("paths", ["{scenario}"], "--plot", ".png"),
    ("pareto", ["{scenario}"], "-o", ".json"),
    ("render", ["{plan}"], "-o", ".gif"),
    ("coordspace", ["{plan}", "--pair", "r1", "r2"], "-o", ".png"),
    ("view", ["{plan}"], "-o", ".html"),
    ("convert", ["{map}"], None, ".map"),
    ("export", ["crazyswarm2", "{plan}"], "--out", ""),
    ("export", ["libmrp", "{plan}"], "--out", ""),
    ("export", ["lacam", "{plan}"], "--out", ""),
    ("export", ["rosbag", "{plan}"], "--out", ""),
    ("compare", ["{scenario}", "--seeds", "1"], "-o", ".png"),
    ("simulate", ["{scenario}", "--method", "force"], "--render", ".gif"),
    ("sweep-report", ["{root}"], "-o", ""),
]
#: Numeric options per command, with the arguments that make the rest of the call valid.
NUMERIC = [
    ("plan", ["{scenario}", "-o", "{root}/n.json"], ["--paths", "--penalty", "--time-limit", "--seed", "--cell-size"]),
    ("paths", ["{scenario}"], ["--k", "--penalty"]),
    ("pareto", ["{scenario}", "-o", "{root}/nf.json"], ["--time-limit", "--max-points", "--paths"]),
    ("check", ["{plan}"], ["--radius-xy", "--radius-z", "--v-max", "--a-max", "--show"]),
    ("render", ["{plan}", "-o", "{root}/n.gif"], ["--frames-per-step", "--fps"]),
    ("simulate", ["{plan}"], ["--noise", "--seed", "--tolerance", "--radius-xy"]),
    ("view", ["{plan}", "-o", "{root}/n.html"], ["--port"]),
    # one seed unless the option is --seeds itself (the last one given counts): the default
    # 20 seeds of both methods take minutes, which would read as a hang
    ("compare", ["{scenario}", "-o", "{root}/nc.png", "--seeds", "1"], ["--seeds", "--noise", "--random-rooms"]),
    ("export", ["crazyswarm2", "{plan}", "--out", "{root}/nx"], ["--height"]),
]
# Not sweep's --workers: a huge count would start that many processes on a shared machine.
#: Commands that read a plan, and how.
PLAN_READERS = [
    ("validate", []),
    ("check", []),
    ("render", ["-o", "{root}/r-{k}.gif"]),
    ("coordspace", ["--pair", "{name}", "r2", "-o", "{root}/c-{k}.png"]),
    ("view", ["-o", "{root}/v-{k}.html"]),
    ("simulate", []),
    ("ros2", []),
    *[("export", [fmt, "--out", "{root}/x-{k}-" + fmt]) for fmt in ("adg", "cflib", "gazebo", "lacam", "libmrp")],
]
SCENARIO_READERS = [
    ("paths", []),
    ("plan", ["-o", "{root}/sp-{k}.json"]),
    ("pareto", ["-o", "{root}/sf-{k}.json"]),
    ("simulate", []),
]
PLAIN = [
    ("info", ["{map}"]),
    ("info", ["/etc/passwd"]),
    ("info", ["/dev/zero"]),
    ("schema", []),
    (
        "plan",
        ["--map", "{root}/tiny-movingai.map", "--scen", "{root}/tiny.scen", "--agents", "2", "-o", "{root}/m.json"],
    ),  # noqa: E501
    ("validate", ["{front}"]),
    ("view", ["{front}", "-o", "{root}/front.html"]),
    ("sweep", ["{root}/missing.yaml"]),
    ("sweep-report", ["{root}/missing"]),
]


def _fill(args: list[str], ws: Workspace, **more) -> list[str]:
    values = {
        "scenario": str(ws.scenario),
        "plan": str(ws.plan),
        "front": str(ws.front),
        "map": str(ws.root / "tiny.map"),
        "root": str(ws.root),
        "spec": str(ws.spec),
        **more,
    }
    return [a.format(**values) if "{" in a else a for a in args]


def all_cases(ws: Workspace) -> list[Case]:
    cases: list[Case] = []
    k = 0
    for command, args, option, suffix in OUTPUTS:
        for kind in OUTPUT_KINDS:
            k += 1
            target, guarded = ws.target(kind, suffix, k)
            full = _fill(args, ws) + ([option, target] if option else [target])
            plan_out = target if command == "plan" else None
            cases.append(Case(command, full, f"output:{kind}", plan_out, guarded))
    for command, args, options in NUMERIC:
        for option in options:
            for value in NUMBERS:
                plan_out = str(ws.root / "n.json") if command == "plan" else None
                cases.append(Case(command, [*_fill(args, ws), option, value], f"number:{option}", plan_out))
    for key, path in ws.named_plans.items():
        for command, args in PLAN_READERS:
            k += 1
            if command == "export":
                full = [args[0], str(path), *_fill(args[1:], ws, k=k, name=NAMES[key])]
            else:
                full = [str(path), *_fill(args, ws, k=k, name=NAMES[key])]
            cases.append(Case(command, full, f"name:{key}"))
    for key, path in ws.edited_plans.items():
        for command, args in PLAN_READERS:
            k += 1
            name = json.loads(path.read_text())["robots"][0]["name"]
            if command == "export":
                full = [args[0], str(path), *_fill(args[1:], ws, k=k, name=name)]
            else:
                full = [str(path), *_fill(args, ws, k=k, name=name)]
            cases.append(Case(command, full, f"edited:{key}"))
    for key, path in ws.named_scenarios.items():
        for command, args in SCENARIO_READERS:
            k += 1
            filled = _fill(args, ws, k=k)
            plan_out = filled[-1] if command == "plan" else None
            cases.append(Case(command, [str(path), *filled], f"name:{key}", plan_out))
    for command, args in PLAIN:
        cases.append(Case(command, _fill(args, ws), "plain", str(ws.root / "m.json") if "--agents" in args else None))
    return cases


#: The fast sample: a few of every family, the same every time.
FAST_FAMILIES = [
    ("plan", "output:proc"),
    ("plan", "output:missing-parents"),
    ("render", "output:dev-full"),
    ("export", "output:link-to-folder"),
    ("view", "output:file-as-parent"),
    ("plan", "number:--time-limit"),
    ("check", "number:--show"),
    ("validate", "name:markup"),
    ("validate", "name:bidi"),
    ("paths", "name:markup"),
    ("plan", "name:escape"),
    ("info", "plain"),
    ("plan", "output:fifo"),
    ("validate", "name:csi"),
    ("check", "edited:short-schedule"),
]


def fast_cases(cases: list[Case]) -> list[Case]:
    chosen = []
    for command, family in FAST_FAMILIES:
        matching = [c for c in cases if c.command == command and c.family == family]
        chosen += matching[:1]
    return chosen


# --- running and judging --------------------------------------------------------------------

_FRAME = re.compile(r'File "([^"]*paretoswarm[/\\][^"]+)", line (\d+)')


def _where(stderr: str) -> str:
    frames = _FRAME.findall(stderr)
    if not frames:
        return "outside paretoswarm"
    path, line = frames[-1]
    return f"{path.replace(os.sep, '/').split('paretoswarm/')[-1]}:{line}"


def _cause(stderr: str) -> str:
    lines = [line for line in stderr.strip().splitlines() if line.strip()]
    last = lines[-1] if lines else ""
    return last.encode("unicode_escape").decode("ascii")[:160]


def _digest(path: str | None) -> str | None:
    if path is None or not os.path.exists(path):
        return None
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _run(command: list[str], timeout: float, cwd: Path, env: dict) -> subprocess.CompletedProcess | None:
    """The finished run, or None when it ran past ``timeout`` (then it and every process it
    started are killed: it runs in a session of its own)."""
    proc = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, cwd=cwd, env=env,
        start_new_session=True,
    )  # fmt: skip
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return None
    return subprocess.CompletedProcess(command, proc.returncode, out, err)


def run_case(case: Case, timeout: float, cwd: Path) -> Outcome:
    command = [sys.executable, "-m", "paretoswarm.cli", case.command, *case.args]
    outcome = Outcome(case.command, case.family, case.args, None)
    before = _digest(case.guarded)
    env = {**os.environ, "COLUMNS": "120"}
    done = _run(command, timeout, cwd, env)
    if done is None:
        outcome.kinds.append("hang")
        return outcome
    outcome.code = done.returncode
    out = done.stdout.decode("utf-8", "replace")
    err = done.stderr.decode("utf-8", "replace")
    if "Traceback (most recent call last)" in err:
        outcome.kinds.append("traceback")
        outcome.where, outcome.cause = _where(err), _cause(err)
    elif done.returncode not in OK_CODES:
        outcome.kinds.append(f"exit {done.returncode}")
        outcome.cause = _cause(err)
    if _RAW.search(out + err):
        outcome.kinds.append("raw control")
        outcome.cause = outcome.cause or _cause(_RAW.search(out + err).group().encode("unicode_escape").decode())
    if case.guarded is not None and _digest(case.guarded) != before:
        outcome.kinds.append("through a link")
    if done.returncode == 0 and case.plan_out and os.path.isfile(case.plan_out):
        check = subprocess.run(
            [sys.executable, "-m", "paretoswarm.cli", "validate", case.plan_out], capture_output=True, timeout=timeout
        )
        if check.returncode != 0:
            outcome.kinds.append("invalid plan")
            outcome.cause = _cause(check.stderr.decode("utf-8", "replace"))
    return outcome


#: The files another engineer is restructuring: their failures are listed, and expected
#: until that work lands (the command line prints names raw and calls no output check for
#: some commands; the scenario reader does not apply the name rule of names.py yet).
RESTRUCTURED = ("cli.py", "api.py", "pareto.py", "scenario.py", "plan.py", "execution/")


def _blame(outcome: Outcome, kind: str) -> str:
    """The file a failure of ``kind`` is due to."""
    if kind == "traceback":
        return outcome.where
    if kind == "raw control":
        return "cli.py (prints text from input files as it is)"
    if kind == "invalid plan" and ".name " in outcome.cause:
        return "scenario.py (reads a name the rule of names.py refuses)"
    return "?"


def outside_restructured(outcome: Outcome) -> bool:
    """A failure in a file outside `RESTRUCTURED` (the hardened modules: output, formats,
    names, validate, viz, exports), or one that cannot be placed (a hang, a write through a
    link, an invalid plan other than by its names)."""
    return any(not _blame(outcome, kind).startswith(RESTRUCTURED) for kind in outcome.kinds)


def run_all(cases: list[Case], jobs: int, timeout: float, cwd: Path) -> list[Outcome]:
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(lambda c: run_case(c, timeout, cwd), cases))


def summary(outcomes: list[Outcome]) -> dict:
    kinds = Counter(k for o in outcomes for k in o.kinds)
    failures = [o for o in outcomes if o.kinds]
    grouped = Counter(
        (o.command, ",".join(o.kinds), " / ".join(_blame(o, k) for k in o.kinds), o.cause) for o in failures
    )
    return {
        "runs": len(outcomes),
        "failed": len(failures),
        "kinds": dict(sorted(kinds.items())),
        "outside_restructured": sum(1 for o in failures if outside_restructured(o)),
        "by_command_and_cause": [
            {"command": c, "kinds": k, "where": w, "cause": cause, "runs": n}
            for (c, k, w, cause), n in sorted(grouped.items(), key=lambda item: (-item[1], item[0]))
        ],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="the small fixed sample (the pytest test's)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--timeout", type=float, default=90.0, help="seconds per run before it counts as a hang")
    parser.add_argument("--report", type=Path, help="write the outcomes and the summary as JSON here")
    parser.add_argument("--seed", type=int, default=0, help="order of the runs (the cases are fixed)")
    parser.add_argument("--family", default="", help="only the cases whose family holds this text, e.g. output:")
    parser.add_argument("--kill-tries", type=int, default=50, help="kill -9 tries of export (the full set only)")
    parser.add_argument(
        "--results", type=Path, help="write the counts the docs quote here (the full set: bench/results/fuzz_cli.json)"
    )
    options = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="paretoswarm-fuzz-cli-") as tmp:
        ws = Workspace(Path(tmp))
        cases = all_cases(ws)
        if options.fast:
            cases = fast_cases(cases)
        cases = [c for c in cases if options.family in c.family]
        random.Random(options.seed).shuffle(cases)
        outcomes = run_all(cases, options.jobs, options.timeout, ws.root)
    result = summary(outcomes)
    if options.report:
        options.report.parent.mkdir(parents=True, exist_ok=True)
        options.report.write_text(json.dumps({"summary": result, "outcomes": [asdict(o) for o in outcomes]}, indent=1))
    print(f"fuzz cli: {result['runs']} runs, {result['failed']} failed {result['kinds']}, "
          f"{result['outside_restructured']} outside the files being restructured")  # fmt: skip
    for row in result["by_command_and_cause"]:
        print(f"  {row['runs']:4d} x {row['command']}: {row['kinds']} at {row['where'] or '-'}: {row['cause']}")
    killed = None
    if not options.fast and not options.family:  # the full set: also kill -9 of exports
        import kill_export

        killed = kill_export.run(options.kill_tries, options.seed)
        print(f"kill -9 export: {killed}")
        options.results = options.results or RESULTS
    if options.results:
        write_results(options.results, result, killed)
    failed = killed is not None and (killed["mixed"] or killed["leftovers_after_next_run"])
    # The restructure has landed: a failure anywhere fails the run (the split by file stays
    # in the report, to say where to look).
    return 1 if result["failed"] or failed else 0


def write_results(path: Path, result: dict, killed: dict | None) -> None:
    """The counts the docs quote (runs, tracebacks, hangs, invalid plans, ... and the kill
    -9 tries), as a small JSON file naming the machine."""
    from paretoswarm.sweep.machine import machine

    kinds = result["kinds"]
    counts = {
        "machine": machine(),
        "runs": result["runs"],
        "failed": result["failed"],
        "tracebacks": kinds.get("traceback", 0),
        "hangs": kinds.get("hang", 0),
        "invalid_plans": kinds.get("invalid plan", 0),
        "raw_control": kinds.get("raw control", 0),
        "through_a_link": kinds.get("through a link", 0),
        "kill_export": killed,
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(counts, indent=1) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    sys.exit(main())
