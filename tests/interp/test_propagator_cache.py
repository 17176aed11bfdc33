"""A mission that propagates forward and backward (GMAT's multiple-shooting tutorials do, at
every solver pass) keeps a table-backed propagator per direction instead of rebuilding it at each
flip.""" 
from __future__ import annotations

import numpy as np

from missionseq.interp.run import run_checked
from missionseq.lang.checker import check
from missionseq.lang.parser import parse_text

SCRIPT = """Create Spacecraft Sat
Sat.DateFormat = UTCGregorian
Sat.Epoch = '01 Jan 2020 00:00:00.000'
Sat.X = 7000
Sat.Y = 0
Sat.Z = 0
Sat.VX = 0
Sat.VY = 7.5
Sat.VZ = 0.5
Create ForceModel FM
FM.PointMasses = {Earth, Luna}
Create Propagator P
P.FM = FM
BeginMissionSequence
Propagate P(Sat) {Sat.Apoapsis}
Propagate BackProp P(Sat) {Sat.Periapsis}
Propagate P(Sat) {Sat.Apoapsis}
Propagate BackProp P(Sat) {Sat.Periapsis}
"""


def test_both_directions_stay_cached(tmp_path, monkeypatch):
    import missionseq.propagation.propagator as mp

    built = []
    real = mp.Propagator.__init__

    def counting(self, *a, **k):
        built.append(1)
        real(self, *a, **k)

    monkeypatch.setattr(mp.Propagator, "__init__", counting)
    r = run_checked(check(parse_text(SCRIPT, "cache.mission")), tmp_path, quiet=True, progress=False)
    # an apsis stop may run up to 10 years, so each direction needs its own table; both are reused
    assert len(built) == 2
    assert np.all(np.isfinite(r["spacecraft"]["Sat"]["state"]))
