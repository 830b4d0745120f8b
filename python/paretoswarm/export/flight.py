"""What the Crazyflie scripts fly, in one file (``flight.json``) beside the trajectory CSVs.

A flight is: take-off one drone at a time from distinct spots (`takeoff`), then either the
uploads — the plan's refined flight when it carries one (`paretoswarm.refine`, docs/flight.md),
else its synchronized step trajectories (`pieces`); the one seam is `source` — flown upload
by upload, or the action dependency graph (``--adg``: each drone ``goTo``s its next
straight run of cells as soon as the moves it depends on are done,
`paretoswarm.execution.adg`), then landing one at a time.

A 2D plan (every cell in plane 0, at or below the floor) is flown at ``height`` metres.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..execution.adg import build_adg, check_acyclic
from ..execution.safety import Envelope
from ..execution.trajectory import Limits, Trajectories, time_parametrize
from ..output import atomic_write, file_names, inside
from ..plan import Plan
from ..refine.flight import Upload
from .pieces import SLOTS, UPLOAD_PIECES, Piece, evaluate, flight_segments
from .source import refined_flight, refined_uploads, step_uploads
from .takeoff import FLOOR, Ground, plan_ground

#: metres: where 2D plans fly unless told otherwise (above a person's reach of a table,
#: below most lab ceilings' motion-capture volume)
DEFAULT_HEIGHT = 1.0

CSV_COLUMNS = ["Duration"] + [f"{axis}^{k}" for axis in ("x", "y", "z", "yaw") for k in range(8)]
CSV_HEADER = ",".join(CSV_COLUMNS)
#: 17 significant digits: a float64 read back is the very number written, so what the
#: clearance checks is what the file holds
CSV_ROW = ",".join(["%.17g"] * len(CSV_COLUMNS))

#: what the uploads fly: `Flight.source`
REFINED, STEPS = "refined flight", "plan steps"


@dataclass(frozen=True)
class Flight:
    """What every export of a plan flies: the ``uploads`` (`refine.flight.Upload`: times in
    seconds, each drone's pieces from the upload's start) and, for replay, the same uploads
    back to back (`positions`)."""

    names: list[str]
    uploads: list[Upload]
    #: REFINED (the plan's refined flight) or STEPS (its synchronized step trajectories)
    source: str
    #: the plan's step trajectories (lifted for 2D plans): the ADG's limits, the steps' goals
    traj: Trajectories
    ground: Ground
    lift: float  #: metres added to z (2D plans)
    #: the dependency graph (format paretoswarm.adg/1, cells' positions included), or why
    #: the plan has none (a rotation: robots that each wait for the next)
    adg: dict | str
    #: per robot (times s, positions (n, 3) m): the plan's cells when the flight is at them
    #: (every step for step flights; each visit's hold for a refined flight)
    goals: list[tuple[np.ndarray, np.ndarray]]
    #: plan steps [first, last] each upload spans (step flights), else None
    steps: list[tuple[int, int]] | None = None

    @property
    def refined(self) -> bool:
        return self.source == REFINED

    @property
    def duration(self) -> float:
        """Seconds of trajectory, the uploads back to back (the hovers between not counted)."""
        return sum(u.end - u.start for u in self.uploads)

    def pieces(self, r: int, k: int) -> list[Piece]:
        """Robot r's pieces in upload k."""
        return self.uploads[k].pieces[r]

    def positions(self, t: np.ndarray) -> np.ndarray:
        """Every robot's position (robots, len(t), 3) at times ``t`` (s) of the uploads back
        to back (a drone holds after its upload's last piece, as the firmware does)."""
        t = np.asarray(t, dtype=float)
        ends = np.cumsum([u.end - u.start for u in self.uploads])
        which = np.minimum(np.searchsorted(ends, t, side="right"), len(self.uploads) - 1)
        out = np.empty((len(self.names), len(t), 3))
        for k in np.unique(which):
            sel = which == k
            local = t[sel] - (ends[k] - (self.uploads[k].end - self.uploads[k].start))
            for r in range(len(self.names)):
                out[r, sel] = evaluate(self.uploads[k].pieces[r], local)
        return out


def is_2d(plan: Plan) -> bool:
    """Every cell in plane 0 and that plane at or below the floor: a ground robot's plan."""
    flat = all(c[2] == 0 for r in plan.robots for c in r.schedule)
    return flat and plan.origin[2] <= FLOOR


def flight_lift(plan: Plan, height: float | None = None) -> float:
    """Metres a plan's cells are raised by when flown: a 2D plan to ``height`` (default
    1.0 m), a 3D plan not at all (a height for it is refused)."""
    if height is not None and not height > 0:
        raise InvalidInputError(f"the flight height must be positive, got {height} m")
    if height is not None and not is_2d(plan):
        raise InvalidInputError(
            f"--height is where a 2D plan flies; this plan is 3D (its cells are {plan.origin[2]:.2f} m and up) "
            "and flies where its cells are"
        )
    return ((height or DEFAULT_HEIGHT) - plan.origin[2]) if is_2d(plan) else 0.0


def takeoff_plan(plan: Plan, height: float | None = None, envelope: Envelope | None = None) -> Ground:
    """The take-off spots and legs every export of ``plan`` uses (Gazebo's spawn spots
    included): `takeoff.plan_ground` on the plan's map, the plan lifted as it flies."""
    envelope = envelope or Envelope.kept(plan.fleet)
    return plan_ground(plan, _blocked(plan), envelope, flight_lift(plan, height))


def make_flight(
    plan: Plan, limits: Limits | None = None, height: float | None = None, envelope: Envelope | None = None
) -> Flight:
    """The checked flight of ``plan``; ``height`` (m) for a 2D plan (default 1.0 m).

    Every export that flies a plan (crazyswarm2, cflib, rosbag) reads it from here, and
    only here: the one place the pieces they carry are made — the plan's refined flight
    when it carries one, its steps otherwise (`source`)."""
    lift = flight_lift(plan, height)
    envelope = envelope or Envelope.kept(plan.fleet)
    traj = time_parametrize(plan, limits)
    traj = Trajectories(traj.names, traj.step, traj.waypoints + np.array([0.0, 0.0, lift]), traj.limits)
    ground = plan_ground(plan, _blocked(plan), envelope, lift)
    refined = refined_flight(plan)
    if refined is None:
        steps = flight_segments(traj, envelope)
        uploads, source = step_uploads(steps, traj.step), STEPS
        goals = [(traj.times, traj.waypoints[r]) for r in range(len(traj.names))]
        spans = [(s.first, s.last) for s in steps]
    else:
        uploads, source, spans = refined_uploads(refined, lift), REFINED, None
        goals = _visits(refined, lift)
    return Flight(traj.names, uploads, source, traj, ground, lift, _adg(plan, lift), goals, spans)


def _visits(refined, lift: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per robot: each visit's hold (a cell centre) and the time the refined flight starts it."""
    out = []
    for nodes in refined.nodes:
        holds = [(s, lo) for kind, _v, s, _e, (lo, _hi) in nodes if kind == "hold"]
        times = np.array([s for s, _ in holds], dtype=float)
        out.append((times, np.array([p for _, p in holds], dtype=float).reshape(-1, 3) + np.array([0.0, 0.0, lift])))
    return out


def _adg(plan: Plan, lift: float) -> dict | str:
    """The dependency graph for ``--adg`` with its cells' positions, or why there is none."""
    adg = build_adg(plan)
    try:
        check_acyclic(adg)
    except InvalidInputError as e:  # the uploads are still fine; --adg refuses
        return str(e)
    data = adg.to_json()
    origin = np.asarray(plan.origin, dtype=float) + np.array([0.0, 0.0, lift])
    for r, robot in enumerate(data["robots"]):
        robot["positions"] = (origin + adg.cells[r] * np.asarray(plan.cell_size)).round(6).tolist()
    return data


def _blocked(plan: Plan) -> np.ndarray:
    if plan.map:
        from ..formats import load_map

        blocked = load_map(plan.map).blocked
        if blocked.ndim == 3:
            return blocked
    cells = np.array([c for r in plan.robots for c in r.schedule])
    return np.zeros(cells.max(axis=0) + 1, dtype=bool)


def write_flight(flight: Flight, out: Path) -> list[Path]:
    """``trajectories/<robot>_<upload>.csv`` (Crazyswarm2's uav_trajectories format: a
    row per piece, the duration then 8 coefficients of x, y, z and yaw, lowest degree
    first) and ``flight.json``."""
    folder = out / "trajectories"
    folder.mkdir(parents=True, exist_ok=True)
    stems = file_names(flight.names)  # a robot name is never a path as it is
    written = []
    for k, upload in enumerate(flight.uploads):
        for name, pieces in zip(flight.names, upload.pieces, strict=True):
            if not 2 <= len(pieces) <= UPLOAD_PIECES:  # the sources guarantee it; never write otherwise
                raise InvalidInputError(f"{name}: {len(pieces)} pieces in upload {k}, not 2 to {UPLOAD_PIECES}")
            rows = np.zeros((len(pieces), len(CSV_COLUMNS)))
            rows[:, 0] = [d for d, _ in pieces]
            rows[:, 1:25] = np.reshape([c for _, c in pieces], (len(pieces), 24))
            path = inside(folder, f"{stems[name]}_{k}.csv")
            lines = [CSV_HEADER] + [CSV_ROW % tuple(row) for row in rows.tolist()]
            atomic_write(path, "\n".join(lines) + "\n")
            written.append(path)
    g = flight.ground
    segments = []
    for k, u in enumerate(flight.uploads):
        entry = {"start": u.start, "duration": u.end - u.start, "at_rest": u.at_rest}
        if flight.steps is not None:
            entry.update(first_step=flight.steps[k][0], last_step=flight.steps[k][1])
        segments.append(entry)
    data = {
        "names": flight.names,
        "source": flight.source,
        "files": {n: stems[n] for n in flight.names},  # trajectories/<file>_<upload>.csv
        "lift": flight.lift,
        "limits": {"v_max": flight.traj.limits.v_max, "a_max": flight.traj.limits.a_max},
        "spots": {n: g.spots[r].round(6).tolist() for r, n in enumerate(flight.names)},
        "up": {n: g.up[r].round(6).tolist() for r, n in enumerate(flight.names)},
        "down": {n: g.down[r].round(6).tolist() for r, n in enumerate(flight.names)},
        "segments": segments,
        "slots": [list(slot) for slot in SLOTS],  # (trajectory id, first piece) of uploads 0, 1, 2, ... in turn
        "adg": flight.adg,
    }
    path = out / "flight.json"
    atomic_write(path, json.dumps(data) + "\n")
    return [*written, path]


# The ADG runner the scripts carry (they run without paretoswarm installed): drones fly
# straight runs of released moves with the commander's degree-7 goTo, and a move counts as
# done when the goTo's polynomial passes its end cell (the commander's own clock).
ADG_RUNNER = '''
PEAK_SPEED, PEAK_ACCELERATION = 35 / 16, 84 / (5 * 5 ** 0.5)


def go_to_duration(distance, v_max, a_max):
    return max(PEAK_SPEED * distance / v_max, (PEAK_ACCELERATION * distance / a_max) ** 0.5)


def passing_fraction(fraction):
    """tau in [0, 1] at which the degree-7 rest-to-rest profile has covered ``fraction``."""
    lo, hi = 0.0, 1.0
    for _ in range(40):
        mid = (lo + hi) / 2
        if 35 * mid**4 - 84 * mid**5 + 70 * mid**6 - 20 * mid**7 < fraction:
            lo = mid
        else:
            hi = mid
    return hi


def run_adg(flight, go_to, now, sleep, tick=0.02):
    """Fly the dependency graph: ``go_to(name, position, duration)`` commands a drone."""
    adg, limits = flight["adg"], flight["limits"]
    if isinstance(adg, str):
        raise SystemExit(f"this plan cannot be flown with --adg: {adg}")
    robots = adg["robots"]
    waits = {}
    for before, after in adg["dependencies"]:
        waits.setdefault(after, []).append(before)
    done, at, passes = set(), [0] * len(robots), [[] for _ in robots]

    def released(r, k):
        return all(m in done for m in waits.get(robots[r]["first_move"] + k, ()))

    while any(at[r] < len(rb["cells"]) - 1 for r, rb in enumerate(robots)):
        t = now()
        for r, rb in enumerate(robots):
            while passes[r] and passes[r][0] <= t:
                passes[r].pop(0)
                done.add(rb["first_move"] + at[r])
                at[r] += 1
        for r, rb in enumerate(robots):
            k, cells = at[r], rb["cells"]
            if passes[r] or k >= len(cells) - 1 or not released(r, k):
                continue
            def move(j):
                return [b - a for a, b in zip(cells[j], cells[j + 1])]

            end = k + 1
            while end < len(cells) - 1 and released(r, end) and move(end) == move(k):
                end += 1
            a, b = rb["positions"][k], rb["positions"][end]
            distance = sum((q - p) ** 2 for p, q in zip(a, b)) ** 0.5
            duration = go_to_duration(distance, limits["v_max"], limits["a_max"])
            go_to(rb["name"], b, duration)
            n = end - k
            passes[r] = [t + duration * passing_fraction(j / n) for j in range(1, n + 1)]
        sleep(tick)
'''


# The upload runner the scripts carry: uploads flown back to back from the two halves of the
# trajectory memory (`pieces.SLOTS`). A trajectory is started in absolute coordinates: the
# firmware's relative start (Crazyswarm2's default) would shift every upload by the drone's
# tracking error at its start, and the errors of successive uploads would add up.
UPLOAD_RUNNER = '''
def run_uploads(flight, upload, start, now, sleep):
    """Fly the uploads back to back. Upload 0 must be written (into slot 0) before; upload
    k + 1 is written into the other slot while upload k flies and started the moment upload
    k ends. ``upload(k, trajectory_id, first_piece)`` writes upload k of every drone,
    ``start(trajectory_id)`` starts it for the whole fleet. An upload written late starts
    late: the fleet waits where the last one ended (at a plan state, or stopped along its
    paths at one instant of the flight, which keeps every pair's clearance). Returns how late
    each upload after the first started, in seconds."""
    slots, segments = flight["slots"], flight["segments"]
    late, ends = [], None
    for k, segment in enumerate(segments):
        if ends is not None:
            late.append(max(0.0, now() - ends))
            sleep(max(0.0, ends - now()))
        start(slots[k % 2][0])
        ends = now() + segment["duration"]
        if k + 1 < len(segments):
            upload(k + 1, *slots[(k + 1) % 2])
    sleep(max(0.0, ends - now()))
    return late
'''
