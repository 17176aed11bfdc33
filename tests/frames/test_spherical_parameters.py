"""GMAT's spherical parameters RA, DEC, RAV, DECV, AZI, FPA against hand-computed geometry
(the definitions of GMAT's StateConversionUtil::CartesianToSphericalRADEC and ...AZFPA)."""
from __future__ import annotations

import math

import pytest

from missionseq.frames.elements import orbit_parameter


@pytest.mark.parametrize("state,want", [
    # position along (1, 1, sqrt 2): RA 45, DEC 45; velocity along -x: RAV 180, DECV 0
    ((5000.0, 5000.0, 5000.0 * math.sqrt(2.0), -7.0, 0.0, 0.0), dict(RA=45.0, DEC=45.0, RAV=180.0, DECV=0.0)),
    # on the x axis moving due east: azimuth 90 (from north towards east), FPA 90 (circular)
    ((7000.0, 0.0, 0.0, 0.0, 7.5, 0.0), dict(RA=0.0, DEC=0.0, AZI=90.0, FPA=90.0)),
    # moving due north and outward at 30 deg above the horizon: AZI 0, FPA 60 (from the radius)
    ((7000.0, 0.0, 0.0, 7.5 * math.sin(math.radians(30)), 0.0, 7.5 * math.cos(math.radians(30))),
     dict(AZI=0.0, FPA=60.0, DECV=60.0)),
    # below the x-y plane, RA in the third quadrant: atan2 gives -135
    ((-1.0e4, -1.0e4, -1.0e4 * math.sqrt(2.0), 0.0, 0.0, -3.0), dict(RA=-135.0, DEC=-45.0, DECV=-90.0)),
])
def test_spherical_parameters(state, want):
    for name, value in want.items():
        assert orbit_parameter(name, state) == pytest.approx(value, abs=1e-10), name
