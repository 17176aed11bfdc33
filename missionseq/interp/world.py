"""The mutable state of a running mission: spacecraft, data objects, burns, hardware fields.

Everything a solver pass may change lives here, so that ``snapshot``/``restore`` can re-run a
``Target`` body from the same start (GMAT restores spacecraft, not variables).
Internal frame: Earth-centred ICRF axes (GMAT's EarthMJ2000Eq); epochs TDB seconds past J2000.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Tank:
    name: str
    fuel_mass: float
    allow_negative: bool


@dataclass
class SpacecraftState:
    """One spacecraft: epoch (TDB s past J2000), Earth-centred ICRF state (km, km/s), masses."""

    name: str
    epoch: float
    rv: np.ndarray
    dry_mass: float
    tanks: dict[str, Tank]
    thrusters: list[str]
    cr: float
    cd: float
    srp_area: float
    drag_area: float
    covariance: np.ndarray | None = None
    #: epoch (TDB s) at which RunCovarianceAnalysis computed ``covariance`` (None: given by the script)
    covariance_epoch: float | None = None
    #: finite burns currently firing on this spacecraft (names)
    active_burns: list[str] = field(default_factory=list)
    #: the format ``Sat.Epoch`` is read and set in (the resource's DateFormat; set in the mission)
    date_format: str = "TAIModJulian"

    @property
    def total_mass(self) -> float:
        return self.dry_mass + sum(t.fuel_mass for t in self.tanks.values())


@dataclass
class World:
    """All mutable values of a run.

    ``fields[(obj, field)]`` holds numeric fields of burns, thrusters and other resources that
    commands may read or set (``Burn.Element1``, ``Thruster1.ThrustDirection1``).
    """

    spacecraft: dict[str, SpacecraftState]
    variables: dict[str, float]
    arrays: dict[str, np.ndarray]
    strings: dict[str, str]
    fields: dict[tuple[str, str], object]
    subscribers_on: dict[str, bool]
    #: epoch each spacecraft's current Propagate started (for ElapsedSecs)
    elapsed_origin: dict[str, float] = field(default_factory=dict)

    def snapshot(self) -> "World":
        """A deep copy of the spacecraft part (what solver passes restore) and of the fields."""
        return World(
            spacecraft=copy.deepcopy(self.spacecraft),
            variables=self.variables,
            arrays=self.arrays,
            strings=self.strings,
            fields=dict(self.fields),
            subscribers_on=self.subscribers_on,
            elapsed_origin=dict(self.elapsed_origin),
        )

    def restore(self, snap: "World", *, fields: bool = False) -> None:
        """Restore the spacecraft from ``snap`` (and the resource fields if ``fields``)."""
        self.spacecraft = copy.deepcopy(snap.spacecraft)
        self.elapsed_origin = dict(snap.elapsed_origin)
        if fields:
            self.fields = dict(snap.fields)
