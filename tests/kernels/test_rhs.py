"""The compiled right-hand side against direct numpy formulas (GMAT's frame definitions)."""
import numpy as np
import pytest

from missionseq.dynamics.forces import ForceModelSpec, build_model, thrust_table
from missionseq.dynamics.thrust import ThrustSpec
from missionseq.kernels.rhs import rhs


def _dy(state, mass, thrusters, fm=ForceModelSpec("Earth"), table=None):
    thr = thrust_table([thrusters], 1, table.bodies if table else (), fm.central_body)
    model = build_model(fm, table, thr)
    y = np.r_[state, mass]
    dy = np.empty(7)
    rhs(0.0, y, dy, 1, 7, model)
    return dy


R = np.array([7000.0, 1200.0, -300.0])
V = np.array([-1.1, 7.0, 0.9])
MU = 398600.4415


def unit(a):
    return a / np.linalg.norm(a)


@pytest.mark.parametrize("axes,direction,expected", [
    ("VNB", (1, 0, 0), unit(V)),
    ("VNB", (0, 1, 0), unit(np.cross(R, V))),
    ("VNB", (0, 0, 1), np.cross(unit(V), unit(np.cross(R, V)))),
    ("LVLH", (1, 0, 0), unit(R)),
    ("LVLH", (0, 0, 1), unit(np.cross(R, V))),
    ("LVLH", (0, 1, 0), np.cross(unit(np.cross(R, V)), unit(R))),
    ("MJ2000Eq", (0, 3, 4), np.array([0, 0.6, 0.8])),
])
def test_thrust_directions(axes, direction, expected):
    th = ThrustSpec(direction, axes, thrust_n=2.0, isp_s=300.0, decrement_mass=True)
    dy = _dy(np.r_[R, V], 50.0, [th])
    grav = -MU * R / np.linalg.norm(R) ** 3
    a_thr = dy[3:6] - grav
    assert np.allclose(a_thr, 2.0e-3 / 50.0 * expected, rtol=1e-12, atol=1e-18)
    assert dy[6] == pytest.approx(-2.0 / (9.81 * 300.0))
    assert np.allclose(dy[:3], V)


def test_two_thrusters_add():
    a = ThrustSpec((1, 0, 0), "VNB", thrust_n=1.0, isp_s=100.0, decrement_mass=True)
    b = ThrustSpec((1, 0, 0), "LVLH", thrust_n=3.0, isp_s=200.0, decrement_mass=True)
    dy = _dy(np.r_[R, V], 10.0, [a, b])
    grav = -MU * R / np.linalg.norm(R) ** 3
    assert np.allclose(dy[3:6] - grav, 1e-3 / 10.0 * (1.0 * unit(V) + 3.0 * unit(R)), rtol=1e-12)
    assert dy[6] == pytest.approx(-(1.0 / (9.81 * 100.0) + 3.0 / (9.81 * 200.0)))


def test_point_mass_with_indirect_term(moon_like_table):
    table, rm = moon_like_table
    fm = ForceModelSpec("Earth", ("Luna",))
    dy = _dy(np.r_[R, V], 1.0, [], fm, table)
    mu_m = fm.mu("Luna")
    d = rm - R
    expected = -MU * R / np.linalg.norm(R) ** 3 + mu_m * (d / np.linalg.norm(d) ** 3 - rm / np.linalg.norm(rm) ** 3)
    assert np.allclose(dy[3:6], expected, rtol=1e-13)


@pytest.fixture
def moon_like_table():
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class T:
        bodies: tuple
        center: str
        t0: float
        seg_len: float
        coef: np.ndarray

    rm = np.array([300000.0, -200000.0, 50000.0])
    coef = np.zeros((1, 2, 3, 4))
    coef[0, :, :, 0] = rm  # constant position: the T_0 coefficient
    return T(("Luna",), "Earth", -10.0, 10.0, coef), rm
