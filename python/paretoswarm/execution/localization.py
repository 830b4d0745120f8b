"""Localization systems a Crazyflie fleet flies with, and the position error to expect.

- ``mocap`` (Vicon, OptiTrack, Qualisys): noise σ 0.005 m, margin 0.015 m — sub-millimetre
  markers; the controller's tracking error dominates (Preiss et al., "Crazyswarm: A large
  nano-quadcopter swarm", ICRA 2017);
- ``lighthouse`` (SteamVR base stations): σ 0.02 m, margin 0.06 m — Taffanel et al.,
  "Lighthouse positioning system: dataset, accuracy, and precision for UAV research", 2021
  (errors of a few centimetres);
- ``loco`` (ultra-wideband): σ 0.10 m, margin 0.30 m — Bitcraze's Loco Positioning System
  documentation (±10 cm).

The margin is three standard deviations of the noise, rounded: the envelope grown by it
keeps two drones apart, and a drone off a wall, in all but about 0.3 % of readings per axis.
The simulator draws its noise from the same σ (``simulate --localization``).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Localization:
    name: str
    noise: float  #: metres, standard deviation of a position reading per axis
    margin: float  #: metres, the envelope's default growth


SYSTEMS = {
    "mocap": Localization("mocap", 0.005, 0.015),
    "lighthouse": Localization("lighthouse", 0.02, 0.06),
    "loco": Localization("loco", 0.10, 0.30),
}
