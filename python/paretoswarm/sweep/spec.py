"""The sweep spec (YAML) and its expansion into run descriptions.

A run description is a plain dict of JSON values (it travels to Dask workers and becomes
the parameter columns of the results table); its ``run_id`` is a hash of everything that
defines the run, so a rerun of the same spec finds the runs it already has.
"""

from __future__ import annotations

import glob
import hashlib
import json
from pathlib import Path
from typing import Annotated, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ..errors import FormatError, InvalidInputError

KINDS = ("plan", "simulate", "compare")
# Test-only kinds (not in --help or the docs): a run that never ends and one that dies.
HIDDEN_KINDS = ("_sleep", "_crash", "_alloc")


class MovingAIInstances(BaseModel):
    """MovingAI maps and their scenario files. ``scen`` may use ``{map}`` for the map's
    file name without its suffix; relative globs are relative to the spec file."""

    model_config = ConfigDict(extra="forbid")
    map: str = Field(description="glob of .map / .3dmap files")
    scen: str = Field("{map}-random-*.scen", description="glob of .scen / .3dscen files per map")


class ScenarioInstances(BaseModel):
    """YAML scenario files (their robots; agent counts do not apply)."""

    model_config = ConfigDict(extra="forbid")
    scenario: str = Field(description="glob of scenario YAML files")


class RandomRooms(BaseModel):
    """The comparison's random 3D rooms (five drones each), rooms 0..count-1."""

    model_config = ConfigDict(extra="forbid")
    random_rooms: int = Field(ge=1, le=1000)


class SolverChoice(BaseModel):
    """A solver and its options; unset options are the scenario's."""

    model_config = ConfigDict(extra="forbid")
    solver: str = "auto"
    paths: int | None = Field(None, ge=1, le=64)
    penalty: float | None = Field(None, ge=0)
    heuristic: Literal["l1", "l2"] | None = None
    strict: bool | None = Field(None, description="the strict collision model (as collision: strict)")
    collision: Literal["cell", "strict", "envelope"] | None = Field(None, description="collision model")
    objective: Literal["makespan", "sum", "lexicographic"] | None = None
    time_limit: float | None = Field(None, gt=0, description="seconds, instead of the spec's time_limit")


class AgentRange(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)
    start: int = Field(alias="from", ge=1)
    stop: int = Field(alias="to", ge=1)
    step: int = Field(1, ge=1)


class SimulationOptions(BaseModel):
    model_config = ConfigDict(extra="forbid")
    noise: float | None = Field(
        None, ge=0, le=10, description="position noise sigma, metres (default: the fleet's localization system's)"
    )
    mode: Literal["protocol", "trajectory"] = "protocol"


class SweepSpec(BaseModel):
    """The sweep file. ``instances`` and ``kind`` are required."""

    model_config = ConfigDict(extra="forbid")
    name: str = Field("sweep", min_length=1)
    kind: Literal["plan", "simulate", "compare", "_sleep", "_crash", "_alloc"] = Field(
        description="plan; simulate (plan, then fly it); compare (the plan and the force method flown)"
    )
    instances: list[
        Annotated[MovingAIInstances | ScenarioInstances | RandomRooms, Field(union_mode="left_to_right")]
    ] = Field(min_length=1)
    agents: list[Annotated[int, Field(ge=1)]] | AgentRange | None = Field(
        None, description="agent counts for MovingAI instances (the first N rows, or a seeded sample)"
    )
    solvers: list[SolverChoice] = Field([SolverChoice()], min_length=1)
    seeds: int | list[int] = Field(1, description="a count (seeds 0..n-1) or a list")
    time_limit: float = Field(60.0, gt=0, description="seconds per run, the hard wall-clock limit")
    memory_limit_mb: int = Field(4096, ge=64, description="address space a run may add, MiB")
    threads: int = Field(1, ge=0, description="threads per run for the core's parallel searches; 0: all cores")
    simulation: SimulationOptions = SimulationOptions()

    @model_validator(mode="after")
    def _agents_for_movingai(self):
        if any(isinstance(i, MovingAIInstances) for i in self.instances) and self.agents is None:
            raise ValueError("MovingAI instances need 'agents' (a list, or from/to/step)")
        return self

    def agent_counts(self) -> list[int]:
        if self.agents is None:
            return []
        if isinstance(self.agents, AgentRange):
            return list(range(self.agents.start, self.agents.stop + 1, self.agents.step))
        return list(self.agents)

    def seed_list(self) -> list[int]:
        return list(range(self.seeds)) if isinstance(self.seeds, int) else list(self.seeds)


def load_spec(path: str | Path) -> SweepSpec:
    """Read and check a sweep spec; errors name the file and the field."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise FormatError(path, None, f"cannot read the sweep spec ({e.strerror})") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        raise FormatError(path, mark.line + 1 if mark else None, "not valid YAML") from None
    if not isinstance(data, dict):
        raise FormatError(path, 1, "a sweep spec is a YAML mapping with at least 'kind' and 'instances'")
    try:
        return SweepSpec.model_validate(data)
    except ValidationError as e:
        err = e.errors()[0]
        loc = ".".join(str(p) for p in err["loc"])
        raise FormatError(path, None, f"{loc}: {err['msg']}") from None


def run_id(run: dict) -> str:
    """A stable id of a run's parameters (16 hex digits of SHA-256 of its canonical JSON)."""
    canonical = json.dumps({k: v for k, v in run.items() if k != "run_id"}, sort_keys=True)
    return hashlib.sha256(canonical.encode()).hexdigest()[:16]


def _glob(pattern: str, base: Path) -> list[Path]:
    full = pattern if Path(pattern).is_absolute() else str(base / pattern)
    return sorted(Path(p).resolve() for p in glob.glob(full, recursive=True))


def _instances(spec: SweepSpec, base: Path) -> list[dict]:
    """Every instance of the spec: a name and how to build it."""
    found = []
    for entry in spec.instances:
        if isinstance(entry, MovingAIInstances):
            maps = _glob(entry.map, base)
            if not maps:
                raise InvalidInputError(f"no map matches {entry.map!r}")
            for m in maps:
                stem = m.name.split(".")[0]
                pattern = entry.scen.replace("{map}", stem)
                scens = _glob(pattern, m.parent) if not Path(pattern).is_absolute() else _glob(pattern, base)
                if not scens:
                    raise InvalidInputError(f"no scenario file matches {pattern!r} next to {m}")
                for s in scens:
                    label = s.stem.removeprefix(stem).strip("-.") or s.stem
                    found.append({"instance": f"{stem} {label}", "source": "movingai", "map": str(m), "scen": str(s)})
        elif isinstance(entry, ScenarioInstances):
            files = _glob(entry.scenario, base)
            if not files:
                raise InvalidInputError(f"no scenario matches {entry.scenario!r}")
            found += [{"instance": f.stem, "source": "scenario", "scenario": str(f)} for f in files]
        else:
            found += [{"instance": f"room {k}", "source": "random_room", "room": k} for k in range(entry.random_rooms)]
    return found


def expand(spec: SweepSpec, base: str | Path = ".") -> list[dict]:
    """The runs of ``spec`` (relative globs resolved against ``base``, the spec's folder),
    in a fixed order: instance, agent count, solver, seed (and method for compare)."""
    from ..request import SOLVERS  # the solver list grows with the product; the core knows it

    for choice in spec.solvers:
        if choice.solver not in SOLVERS:
            raise InvalidInputError(f"unknown solver {choice.solver!r} (expected one of {', '.join(SOLVERS)})")
    runs = []
    for inst in _instances(spec, Path(base)):
        counts = spec.agent_counts() if inst["source"] == "movingai" else [None]
        for agents in counts:
            for choice in spec.solvers:
                for seed in spec.seed_list():
                    for method in ("plan", "force") if spec.kind == "compare" else (None,):
                        run = {
                            "kind": spec.kind,
                            **inst,
                            "agents": agents,
                            "solver": choice.solver,
                            "options": json.dumps(
                                choice.model_dump(exclude={"solver", "time_limit"}, exclude_none=True)
                            ),
                            "seed": seed,
                            "method": method,
                            "time_limit": choice.time_limit or spec.time_limit,
                            "memory_limit_mb": spec.memory_limit_mb,
                            "threads": spec.threads,
                            "noise": spec.simulation.noise if spec.kind in ("simulate", "compare") else None,
                            "mode": spec.simulation.mode if spec.kind == "simulate" else None,
                        }
                        run["run_id"] = run_id(run)
                        runs.append(run)
    return runs
