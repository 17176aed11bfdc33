"""GMAT's published finite-burn tutorial results, reproduced.

Source: GMAT User Guide, "Target Finite Burn to Raise Apogee" tutorial (nasa/GMAT
``doc/help/src/Tut_TargetFiniteBurn.xml``, R2020a): DefaultSC (epoch 01 Jan 2000 11:59:28.000
UTC, SMA 7191.938817629 km, ECC 0.02454974900598, INC 12.85008005658, RAAN 306.6148021947,
AOP 314.1905515359, TA 99.8877493320 deg, EarthMJ2000Eq; 850 kg dry, ChemicalTank 756 kg),
DefaultProp (RungeKutta89 defaults, Earth JGM-2 4x4), ChemicalThruster C1 = 1000 N, K1 = 300 s,
VNB (1, 0, 0), DecrementMass. Sequence: Propagate to Periapsis; BeginFiniteBurn; Propagate
BurnDuration; EndFiniteBurn; Propagate to Apoapsis. GMAT's converged BurnDuration is
1213.19316329 s; GMAT reports at the end of the burn a fuel mass of 343.76990815648 kg and a mean
anomaly of 25.13 deg, and at apoapsis RMAG = 11999.999998192 km (targeted to 0.1 km).
"""
import numpy as np
import pytest

from missionseq.dynamics.gravity_field import load_gravity_field
from missionseq.dynamics.thrust import chemical_thrust_isp
from missionseq.frames.elements import cartesian_to_keplerian, keplerian_to_cartesian
from missionseq.propagation import (ForceModelSpec, IntegratorSpec, Propagator, PropagatorSpec,
                                    ThrustSpec, apoapsis, periapsis)
from missionseq.time import to_tdb

BURN = 1213.19316329


@pytest.fixture(scope="module")
def tutorial():
    grav = load_gravity_field("JGM2", 4, 4)
    fm = ForceModelSpec("Earth", gravity=grav)
    t0 = to_tdb(21545.0, "A1ModJulian")
    prop = Propagator(PropagatorSpec(IntegratorSpec("RungeKutta89"), fm), None, (t0, t0 + 2 * 86400.0))
    y0 = keplerian_to_cartesian(7191.938817629, 0.02454974900598, 12.85008005658, 306.6148021947,
                                314.1905515359, 99.8877493320, grav.mu)
    run = prop.start(t0, y0, [850.0 + 756.0])
    run.advance(t0 + 86400.0, events=[periapsis()])
    F, isp = chemical_thrust_isp([1000.0], [300.0], pressure_kpa=1500.0)  # GMAT tank default 1500 kPa
    run.set_thrust([[ThrustSpec((1.0, 0.0, 0.0), "VNB", thrust_n=F, isp_s=isp, decrement_mass=True)]])
    end_burn = run.advance(run.t + BURN)
    run.set_thrust(None)
    apo = run.advance(run.t + 86400.0, events=[apoapsis()])
    return grav, end_burn, apo


def test_fuel_mass_at_end_of_burn(tutorial):
    _, end_burn, _ = tutorial
    # constant mass flow F/(g Isp) with GMAT's g = 9.81 m/s^2 (with 9.80665 the fuel would be
    # 343.62 kg). The 1e-6 kg we differ by is a burn 3e-6 s longer than GMAT's, the size of
    # GMAT's stopping-condition tolerance on the elapsed time; the tolerance here is 1e-5 kg.
    assert end_burn.masses[0] - 850.0 == pytest.approx(343.76990815648, abs=1e-5)


def test_mean_anomaly_at_end_of_burn(tutorial):
    grav, end_burn, _ = tutorial
    ma = cartesian_to_keplerian(end_burn.states[0], grav.mu).MA
    assert ma == pytest.approx(25.13, abs=0.01)


def test_apoapsis_radius(tutorial):
    """GMAT's 11999.999998192 km is matched to 2.1e-5 km (we get 11999.999977667 km), so the
    tolerance is 5e-5 km, not the 0.1 km the Target aimed for. What the 2 cm are *not*: the burn
    length (a burn 3.0e-6 s shorter, which matches GMAT's fuel mass exactly, lowers the apoapsis
    by another 1.8e-5 km), nor UT1-UTC (+0.3555 s on 2000-01-01, ignored here: it lowers it by
    1.1e-5 km). Left: GMAT's Earth orientation (FK5 with EOP; here IAU 2006/2000A) in the 4x4
    field, and GMAT's own step sequence -- effects of that order over a 1.1-hour arc."""
    _, _, apo = tutorial
    assert apo.fired == 0
    assert np.linalg.norm(apo.states[0, :3]) == pytest.approx(11999.999998192, abs=5e-5)
