"""The Crazyflie pieces follow the plan's timing and keep its clearance, under any collision
model: checked by dense sampling here (an oracle independent of the export's Bernstein
bounds), and the Bernstein bounds themselves against sampling."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from paretoswarm.execution.safety import Envelope
from paretoswarm.execution.trajectory import time_parametrize
from paretoswarm.export.clearance import TOLERANCE, bernstein, keeps, shifted
from paretoswarm.export.flight import make_flight
from paretoswarm.export.pieces import MAX_LEAD, MAX_RUN, evaluate, flight_segments, timing_offset_bound
from paretoswarm.plan import Plan, RobotPlan

SAMPLES_PER_STEP = 200


def plan_of(schedules: dict[str, list[tuple]], cell=(0.5, 0.5, 0.5), origin=(0.0, 0.0, 0.5)) -> Plan:
    m = max(len(s) for s in schedules.values()) - 1
    padded = {n: s + [s[-1]] * (m + 1 - len(s)) for n, s in schedules.items()}
    robots = [RobotPlan(n, s[0], s[-1], list(dict.fromkeys(s)), 0, s, m) for n, s in padded.items()]
    return Plan(None, cell, origin, "cell", m, 0, 0, robots)


def exported(traj, envelope, limit=31) -> list[list]:
    segments = flight_segments(traj, envelope, limit)
    return [[p for s in segments for p in s.pieces[r]] for r in range(len(traj.names))]


def window_clearances(positions: np.ndarray, radii: np.ndarray, steps: int) -> np.ndarray:
    """(pairs, steps) least sampled scaled distance of every pair on every step window."""
    n = len(positions)
    out = []
    for a in range(n):
        for b in range(a + 1, n):
            d = np.linalg.norm((positions[a] - positions[b]) / radii, axis=1)
            out.append([d[k * SAMPLES_PER_STEP : (k + 1) * SAMPLES_PER_STEP + 1].min() for k in range(steps)])
    return np.array(out)


def assert_keeps_the_plans_clearance(traj, pieces, envelope):
    """On every step window every pair keeps min(1, the reference's clearance there)."""
    steps = traj.waypoints.shape[1] - 1
    t = np.linspace(0, traj.duration, steps * SAMPLES_PER_STEP + 1)
    ours = np.stack([evaluate(p, t) for p in pieces])
    reference = traj.positions(t)
    got = window_clearances(ours, envelope.radii, steps)
    want = np.minimum(1.0, window_clearances(reference, envelope.radii, steps))
    # the reference is sampled too: its sampled minimum is at most 3e-3 above its true one
    assert np.all(got >= want - 4e-3), f"closest {got.min():.4f} where the plan keeps {want.min():.4f}"


def assert_follows_the_timing(traj, pieces, lead_steps):
    """Every exported position is where the reference is within ``lead_steps`` steps."""
    steps, per_step, every = traj.waypoints.shape[1] - 1, 1000, 25
    dense = np.linspace(0, traj.duration, steps * per_step + 1)
    half = int(lead_steps * per_step)
    tolerance = 3e-3 * float(np.max(np.abs(np.diff(traj.waypoints, axis=1))))  # a dense sample's move
    for r, p in enumerate(pieces):
        reference = np.pad(traj.positions(dense)[r], ((half, half), (0, 0)), mode="edge")
        windows = np.lib.stride_tricks.sliding_window_view(reference, 2 * half + 1, axis=0)[::every]
        ours = evaluate(p, dense[::every])
        gap = np.linalg.norm(windows - ours[:, :, None], axis=1).min(axis=1)
        assert gap.max() <= tolerance + 1e-9, f"{traj.names[r]} is {gap.max():.4f} m off the reference's timing"


def test_the_timing_bound_holds_for_merged_runs_and_limits_their_length():
    assert timing_offset_bound(1) < 1e-3
    assert timing_offset_bound(MAX_RUN) <= MAX_LEAD < timing_offset_bound(MAX_RUN + 1)
    # the bound is an upper bound of the sampled offset, and close to it
    for n in (2, 3, 5):
        x = np.linspace(0, n, 40_001)
        sampled = _sampled_offset(n, x)
        assert sampled <= timing_offset_bound(n) <= sampled + 5e-3


def _sampled_offset(n: int, x: np.ndarray) -> float:
    from paretoswarm.execution.trajectory import profile

    def inverse(v):
        lo, hi = np.zeros_like(v), np.ones_like(v)
        for _ in range(50):
            mid = (lo + hi) / 2
            lo, hi = np.where(profile(mid) < v, mid, lo), np.where(profile(mid) < v, hi, mid)
        return lo

    j = np.minimum(np.floor(x), n - 1)
    return float(np.abs(n * inverse(x / n) - (j + inverse(x - j))).max())


def test_oval20_cell_model_pieces_keep_the_plans_clearance_and_timing(fixtures):
    plan = Plan.load(fixtures / "oval20-6-cell.plan.json")
    flight = make_flight(plan)
    envelope = Envelope.kept(plan.fleet)
    pieces = [[p for u in flight.uploads for p in u.pieces[r]] for r in range(len(plan.robots))]
    assert_keeps_the_plans_clearance(flight.traj, pieces, envelope)
    assert_follows_the_timing(flight.traj, pieces, MAX_LEAD)
    # merging still saves pieces: fewer than one a step
    assert max(map(len, pieces)) < max(len(flight.traj.pieces(n)) for n in flight.traj.names)


def test_a_wait_is_not_folded_into_the_run_after_it():
    # "late" waits 5 steps at (1, 4), then descends the column "mover" has just left:
    # folded into its descent, the wait would start it moving at t = 0
    mover = [(1, 0, 0), (1, 1, 0), (1, 2, 0), (2, 2, 0), (3, 2, 0), (3, 2, 0), (3, 2, 0)]
    late = [(1, 4, 0)] * 6 + [(1, 3, 0), (1, 2, 0), (1, 1, 0)]
    plan = plan_of({"mover": mover, "late": late}, cell=(0.2, 0.2, 0.2))
    traj = time_parametrize(plan)
    pieces = exported(traj, Envelope.kept(plan.fleet))
    # it rests until the reference leaves, at step 5
    assert evaluate(pieces[1], np.linspace(0, 5 * traj.step, 50)) == pytest.approx(traj.waypoints[1, :1].repeat(50, 0))
    assert_keeps_the_plans_clearance(traj, pieces, Envelope.kept(plan.fleet))


@st.composite
def random_walks(draw):
    """2-4 robots walking randomly (waits, straight runs, turns) on a small 3D grid, cells
    of random size: plans under any collision model, the cell model's contacts included."""
    n = draw(st.integers(2, 4))
    steps = draw(st.integers(2, 14))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    moves = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]])
    schedules = {}
    for r in range(n):
        cell = np.array([rng.integers(0, 4), rng.integers(0, 4), rng.integers(0, 2)])
        path, direction = [tuple(int(v) for v in cell)], moves[rng.integers(0, 6)]
        for _ in range(steps):
            roll = rng.random()
            if roll < 0.3:
                pass  # wait
            else:
                if roll > 0.8:
                    direction = moves[rng.integers(0, 6)]
                nxt = cell + direction
                if np.all(nxt >= 0) and np.all(nxt < [5, 5, 3]):
                    cell = nxt
            path.append(tuple(int(v) for v in cell))
        schedules[f"r{r}"] = path
    size = tuple(draw(st.sampled_from([0.1, 0.2, 0.3, 0.5])) for _ in range(3))
    return plan_of(schedules, cell=size)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_walks(), st.sampled_from([2, 4, 31]))
def test_random_plans_keep_their_clearance_and_timing_whatever_the_model(plan, limit):
    traj = time_parametrize(plan)
    envelope = Envelope.kept(plan.fleet)
    pieces = exported(traj, envelope, limit)
    for p in pieces:
        assert sum(d for d, _ in p) == pytest.approx(traj.duration)
    assert_keeps_the_plans_clearance(traj, pieces, envelope)
    assert_follows_the_timing(traj, pieces, MAX_LEAD)


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.05, 2.0))
def test_the_bernstein_bound_is_never_above_the_sampled_minimum(seed, required):
    rng = np.random.default_rng(seed)
    coeffs = rng.normal(size=(3, 3, 8)) * np.array([1, 3, 3, 2, 1, 0.5, 0.2, 0.1])
    control = bernstein(coeffs)
    ok = keeps(control, np.full(3, required))
    u = np.linspace(0, 1, 20_001)
    sampled = np.linalg.norm(np.stack([np.polynomial.polynomial.polyval(u, c.T) for c in coeffs]), axis=1).min(axis=1)
    assert np.all(sampled[ok] >= required - TOLERANCE - 1e-9)
    # what it refuses comes close to the requirement somewhere (it is not merely cautious)
    assert np.all(sampled[~ok] < required + 1e-3)


def test_a_contact_between_samples_is_found():
    # two robots crossing at speed: inside the envelope for 1/200 of the window only, between
    # samples 40 to a window would take
    coeffs = np.zeros((1, 3, 8))
    coeffs[0, 0, :2] = [-(0.5 + 1 / 80) * 40, 40]  # x = 40 (u - 0.5 - 1/80): zero between samples
    coeffs[0, 1, 0] = 0.2
    samples = np.linspace(0, 1, 41)
    assert np.abs(np.polynomial.polynomial.polyval(samples, coeffs[0, 0])).min() > 0.4
    assert not keeps(bernstein(coeffs), np.array([1.0]))[0]


def test_shifted_pieces_are_the_same_polynomial():
    rng = np.random.default_rng(3)
    coeffs = rng.normal(size=(3, 8))
    t0, h = 0.7, 1.9
    u = np.linspace(0, 1, 101)
    moved = shifted(coeffs, t0, h)
    want = np.polynomial.polynomial.polyval(t0 + h * u, coeffs.T)
    assert np.polynomial.polynomial.polyval(u, moved.T) == pytest.approx(want)
