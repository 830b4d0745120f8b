"""`check`: the continuous-time safety of a plan flown with synchronized steps under its
fleet model — every pair's closest approach against the body grown by the margin (what the
plan keeps clear, so that errors within the margin never bring two robots inside their
bodies), exact (see `safety`)."""

from __future__ import annotations

from dataclasses import dataclass

from ..plan import Plan
from .safety import Clearance, Envelope, cell_model_is_safe, pair_clearances
from .trajectory import Limits, Trajectories, time_parametrize


@dataclass(frozen=True)
class CheckReport:
    """``pairs``: every pair's closest approach against ``kept``, closest first;
    ``intrusions`` those below 1; ``body_clearance``: the least clearance against the body
    alone (what a perfectly tracked flight keeps); ``cells_safe``: every plan of this
    collision model on these cells keeps ``kept`` clear."""

    trajectories: Trajectories
    kept: Envelope
    body: Envelope
    pairs: list[Clearance]
    intrusions: list[Clearance]
    body_clearance: float
    cells_safe: bool


def check_plan(plan: Plan) -> CheckReport:
    """The safety report of ``plan`` under its own fleet (limits, body, margin, model)."""
    traj = time_parametrize(plan, Limits.of(plan.fleet))
    kept, body = Envelope.kept(plan.fleet), Envelope.body(plan.fleet)
    pairs = pair_clearances(traj, kept)
    body_clearance = min((c.clearance for c in pair_clearances(traj, body)), default=float("inf"))
    cells_safe = cell_model_is_safe(plan.cell_size, kept, strict=plan.collision == "strict")
    return CheckReport(traj, kept, body, pairs, [c for c in pairs if c.intrudes], body_clearance, cells_safe)
