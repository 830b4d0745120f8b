"""The planner against the force method: the seed's drone instances on its two
maps (4 drones, where both methods apply) and five random 3D rooms, 20 noise seeds each,
at the noise of each fleet's localization system (Lighthouse, σ = 0.02 m: what the safe
defaults plan for). Same table as `paretoswarm compare`."""

from __future__ import annotations

from pathlib import Path

from paretoswarm.sweep.compare import compare, room_instance, scenario_instance, summary

SCENARIOS = Path(__file__).parent / "scenarios"

SEEDS = 20


def run() -> list[dict]:
    # The seed's drones 0-3 on its maps, as bench/instances.py places them (written out as YAML).
    cases = {f"{m} 4 drones": scenario_instance(SCENARIOS / f"{m}-4-drones.yaml") for m in ("random20", "oval20")}
    cases |= {f"room {k}": room_instance(k) for k in range(5)}
    return summary(compare(cases, seeds=SEEDS))
