"""The README and docs/*.md cannot drift from the product: every ```sh, ```bash and ```console
block runs, and the generated tables are what the benchmark CSVs give.

How a page's blocks run: one fresh temporary folder per page, holding copies of the inputs a
reader of a clone has (``python/paretoswarm/examples/``, ``tests/data/``) and, for the docs
pages, ``plan.json``: the doughnut's plan of the README's tour. The blocks of a page run in
order in that folder (a later block may use what an earlier one wrote), each as
``bash -e -o pipefail``, with the environment's ``paretoswarm`` and ``python`` first on PATH.
A block must exit 0, or with the code a comment in it states (``# exit code 2``), which then
is the code of its last command. In a ```console block only the ``$ `` lines run.

A block that must not run (installing, ``make``, long benchmarks, hardware) is marked by an
HTML comment ``<!-- no-test -->`` on the line before its fence; they are counted, and a block
that runs ``make`` without the mark fails (it would recurse into the suite).

The pages run two at a time: each block is a few processes that mostly import numpy and
friends, and the whole file must stay within seconds of the suite's budget.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest
from markdown_it import MarkdownIt

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SHELL_LANGUAGES = {"sh", "bash", "console"}
NO_TEST = "<!-- no-test -->"
EXIT_CODE = re.compile(r"#.*\bexit code (\d+)")
MAKE = re.compile(r"(^|[;&|(]\s*|\$\s+)make\b", re.M)
#: what a reader of a clone has at hand, copied into each page's folder
INPUTS = ("python/paretoswarm/examples", "tests/data")
#: a block that takes longer is a defect of the page: keep examples small
BLOCK_TIMEOUT_S = 120
#: the marked blocks stay few: the docs are tested, not described
MAX_NOT_RUN = 12


@dataclass(frozen=True)
class Block:
    page: Path
    line: int  #: 1-based line of the opening fence
    language: str
    source: str
    run: bool

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"

    def script(self) -> str:
        if self.language != "console":
            return self.source
        commands, continued = [], False
        for line in self.source.splitlines():
            if line.startswith("$ ") or continued:
                commands.append(line[2:] if line.startswith("$ ") and not continued else line)
                continued = line.endswith("\\")
        return "\n".join(commands) + "\n"

    def expected_exit(self) -> int:
        codes = EXIT_CODE.findall(self.source)
        return int(codes[-1]) if codes else 0


def shell_blocks(page: Path) -> list[Block]:
    """The page's shell blocks, in order, each with whether it is marked not to run."""
    text = page.read_text(encoding="utf-8")
    lines = text.splitlines()
    blocks = []
    for token in MarkdownIt("commonmark").parse(text):
        language = token.info.split()[0] if token.info.strip() else ""
        if token.type != "fence" or language not in SHELL_LANGUAGES:
            continue
        start = token.map[0]
        before = next((lines[i].strip() for i in range(start - 1, -1, -1) if lines[i].strip()), "")
        blocks.append(Block(page, start + 1, language, token.content, run=before != NO_TEST))
    return blocks


def _environment() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env.update(COLUMNS="100", NO_COLOR="1", TERM="dumb", MPLBACKEND="Agg")
    env.pop("VIRTUAL_ENV", None)
    return env


def _copy_inputs(folder: Path) -> Path:
    for part in INPUTS:
        shutil.copytree(ROOT / part, folder / part, ignore=shutil.ignore_patterns("__pycache__", "*.py"))
    return folder


@cache
def _tour_plan(base: Path) -> Path:
    """The doughnut's plan as the tour makes it, once (through the API: no process to
    start); its map is named relative to it, so a copy beside the same inputs reads."""
    from paretoswarm import load_scenario, plan

    folder = _copy_inputs(base / "_tour")
    scenario = load_scenario(folder / "python/paretoswarm/examples/doughnut.yaml")
    return plan(scenario).save(folder / "plan.json")


def _folder(page: Path, base: Path) -> Path:
    folder = _copy_inputs(base / page.stem)
    if page.parent.name == "docs":
        shutil.copy(_tour_plan(base), folder / "plan.json")
    return folder


@dataclass(frozen=True)
class Outcome:
    block: Block
    code: int | None  #: None: timed out
    output: str
    seconds: float


def _run_page(page: Path, base: Path) -> list[Outcome]:
    folder, env, outcomes = _folder(page, base), _environment(), []
    for block in shell_blocks(page):
        if not block.run:
            continue
        started = time.monotonic()
        try:
            done = subprocess.run(
                ["bash", "-e", "-o", "pipefail", "-c", block.script()],
                cwd=folder,
                env=env,
                capture_output=True,
                text=True,
                timeout=BLOCK_TIMEOUT_S,
                stdin=subprocess.DEVNULL,
            )
            code, output = done.returncode, done.stdout + done.stderr
        except subprocess.TimeoutExpired as e:
            code, output = None, f"timed out after {BLOCK_TIMEOUT_S} s\n{e.stdout or ''}{e.stderr or ''}"
        outcomes.append(Outcome(block, code, output, time.monotonic() - started))
        if code != block.expected_exit():
            break  # later blocks may need what this one should have written
    return outcomes


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory) -> dict[Path, list[Outcome]]:
    base = tmp_path_factory.mktemp("docs")
    _tour_plan(base)  # before the threads: made once
    with ThreadPoolExecutor(max_workers=2) as pool:
        done = dict(zip(PAGES, pool.map(lambda p: _run_page(p, base), PAGES), strict=True))
    ran = sorted((o for page in done.values() for o in page), key=lambda o: -o.seconds)
    slowest = ", ".join(f"{o.block.where} {o.seconds:.1f} s" for o in ran[:5])
    print(f"\ndoc blocks: {len(ran)} run, {sum(o.seconds for o in ran):.1f} s in all; slowest: {slowest}")
    return done


def test_pages_exist():
    names = {p.name for p in PAGES}
    assert "README.md" in names and "index.md" in names and "cli.md" in names, names


def test_no_block_runs_make_unmarked():
    offenders = [b.where for p in PAGES for b in shell_blocks(p) if b.run and MAKE.search(b.script())]
    assert not offenders, f"blocks that run make must be marked {NO_TEST}: {offenders}"


def test_marked_blocks_stay_few(capsys):
    blocks = [b for p in PAGES for b in shell_blocks(p)]
    marked = [b.where for b in blocks if not b.run]
    with capsys.disabled():
        run = len(blocks) - len(marked)
        print(f"\ndoc blocks: {len(blocks)} shell blocks, {run} run, {len(marked)} marked not to run")
    assert len(blocks) - len(marked) >= 10, "the pages should show what the commands do, and run it"
    assert len(marked) <= MAX_NOT_RUN, marked


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_shell_block_runs(page, outcomes):
    for outcome in outcomes[page]:
        want = outcome.block.expected_exit()
        assert outcome.code == want, (
            f"{outcome.block.where}: exit {outcome.code}, the page says {want}\n"
            f"--- block\n{outcome.block.source}--- output\n{outcome.output[-3000:]}"
        )
    assert len(outcomes[page]) == sum(b.run for b in shell_blocks(page))


def test_a_failing_block_is_caught(tmp_path):
    """The runner itself: a block that fails where the page says 0 is reported, a stated
    code is honoured, and console blocks run their $ lines only."""
    page = tmp_path / "page.md"
    page.write_text(
        "```sh\nfalse\necho unreachable\n```\n\n"
        "```sh\nexit 3  # exit code 3\n```\n\n"
        "<!-- no-test -->\n```bash\nmake bench\n```\n\n"
        "```console\n$ echo hi\nhi\n$ test -f nothing.txt || \\\n  true\n```\n",
        encoding="utf-8",
    )
    blocks = shell_blocks(page)
    assert [b.run for b in blocks] == [True, True, False, True]
    assert [b.expected_exit() for b in blocks] == [0, 3, 0, 0]
    assert blocks[3].script() == "echo hi\ntest -f nothing.txt || \\\n  true\n"
    assert MAKE.search(blocks[2].script()) and not MAKE.search("uv run makers")
    codes = [
        subprocess.run(["bash", "-e", "-o", "pipefail", "-c", b.script()], cwd=tmp_path).returncode for b in blocks
    ]
    assert codes[0] == 1 and codes[1] == 3 and codes[3] == 0


# ---- the generated tables ---------------------------------------------------------------------


@cache
def _readme_tables():
    sys.path.insert(0, str(ROOT / "bench"))
    try:
        import readme_tables
    finally:
        sys.path.remove(str(ROOT / "bench"))
    return readme_tables


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_generated_tables_are_the_csvs(page):
    tables = _readme_tables()
    text = page.read_text(encoding="utf-8")
    assert tables.render(text, tables.RESULTS) == text, (
        f"{page.name}: a generated table differs from bench/results/: run `uv run python bench/readme_tables.py`"
    )


def test_readme_has_the_headline_table():
    tables = _readme_tables()
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = re.search(r"<!-- bench:headline -->\n(.*?)\n<!-- /bench:headline -->", text, re.S)
    assert block, "README.md has no <!-- bench:headline --> block"
    assert block.group(1) == tables.headline(tables.RESULTS)
    assert "| coordination |" in block.group(1) and "Measured on" in block.group(1)


def test_the_headline_names_each_refined_flight_against_its_solo_legs(tmp_path):
    tables = _readme_tables()
    header = (
        "instance,robots,refined_s,solo_timeoptimal_s,executed_median_s,executed_over_adg,runs,"
        "runs_with_intrusion,refine_s"
    )
    (tmp_path / "refine_rooms_50_200.csv").write_text(
        f"# box\n{header}\nroom 200 seed 2200,200,40.0,40.0,60.0,0.9,100,0,51.04\n", encoding="utf-8"
    )
    (tmp_path / "refine_targets.csv").write_text(
        f"# box\n{header}\ndoughnut,4,10.8,15.0,13.5,0.5,100,1,5.0\n", encoding="utf-8"
    )
    rows = [line for line in tables.headline(tmp_path).splitlines() if line.startswith("| flight")]
    assert rows == [
        "| flight | doughnut, 4 drones, smooth | planned 10.8 s, executed 13.5 s under delays"
        " (0.90× solo legs, 0.5× the ADG); 1 of 100 runs intrude | refined in 5.0 s | refine_targets.csv |",
        "| flight | room 200, 200 drones, smooth | planned 40.0 s, executed 60 s under delays"
        " (1.50× solo legs, 0.9× the ADG); 0 of 100 runs intrude | refined in 51.0 s | refine_rooms_50_200.csv |",
    ]


def test_render_redraws_a_stale_table(tmp_path):
    """The check above can fail: a table edited by hand is put back from its CSV."""
    tables = _readme_tables()
    (tmp_path / "force.csv").write_text(
        "machine,map,robots,simulated_s,wall_s,x_real_time\nbox,m,3,20.0,0.1,200.0\n", encoding="utf-8"
    )
    stale = "before\n<!-- bench:force -->\n| made up |\n<!-- /bench:force -->\nafter\n"
    fresh = tables.render(stale, tmp_path)
    assert fresh != stale and "Measured on box." in fresh and "| m | 3 | 20.0 | 0.1 | 200× |" in fresh
    assert tables.render(fresh, tmp_path) == fresh
    missing = "<!-- bench:seed -->\nkept\n<!-- /bench:seed -->"
    assert tables.render(missing, tmp_path) == missing  # no seed.csv there: left as it is


# ---- the command-line reference -----------------------------------------------------------------


def _commands():
    import typer
    from paretoswarm.cli import app

    return typer.main.get_command(app).commands


def _sections(text: str) -> dict[str, str]:
    """docs/cli.md's sections, by the command of their heading ``## `paretoswarm CMD` ``."""
    parts = re.split(r"^## `paretoswarm ([a-z0-9-]+)`.*$", text, flags=re.M)
    return dict(zip(parts[1::2], parts[2::2], strict=True))


#: options of every command, described once at the top of docs/cli.md
COMMON_OPTIONS = ("--help", "--quiet")


def test_cli_reference_covers_every_command_and_option():
    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    top, sections = text.split("\n## ", 1)[0], _sections(text)
    problems = [f"{opt} is not described at the top" for opt in COMMON_OPTIONS if opt not in top]
    for name, command in sorted(_commands().items()):
        if name not in sections:
            problems.append(f"no section for `paretoswarm {name}`")
            continue
        for param in command.params:
            for opt in param.opts:
                if opt.startswith("--") and opt not in COMMON_OPTIONS and opt not in sections[name]:
                    problems.append(f"`paretoswarm {name}`: {opt} is not described")
    problems += [f"a section for `paretoswarm {n}`, which is no command" for n in sections if n not in _commands()]
    assert not problems, "\n".join(problems)
