"""The Butcher tableaux satisfy the Runge-Kutta order conditions (outside truth: the theory)."""
import numpy as np
import pytest

from missionseq.kernels.tableaus import TABLEAUS

# (name, order of the propagated solution, order of the embedded one)
CASES = [("RungeKutta89", 9, 8), ("PrinceDormand78", 8, 7), ("PrinceDormand45", 5, 4),
         ("PrinceDormand853", 8, 5), ("RungeKutta56", 6, 5)]


@pytest.mark.parametrize("name,p,q", CASES)
def test_quadrature_and_row_sum_conditions(name, p, q):
    a, b, e, c, order = TABLEAUS[name]()
    assert np.allclose(a.sum(axis=1), c, atol=1e-12)
    # quadrature conditions b . c^k = 1/(k+1) for k < p
    for k in range(p):
        assert b @ c**k == pytest.approx(1.0 / (k + 1), abs=1e-13)
    # embedded solution b - e integrates polynomials to its order, and the error weights sum to 0
    bh = b - e
    for k in range(q):
        assert bh @ c**k == pytest.approx(1.0 / (k + 1), abs=1e-12)
    assert abs(e.sum()) < 1e-13
    # a 2nd-level condition: b . (A c^k) = 1/((k+1)(k+2))
    for k in range(min(p - 1, 6)):
        assert b @ (a @ c**k) == pytest.approx(1.0 / ((k + 1) * (k + 2)), abs=1e-12)
    # the explicit embedded estimate must differ from the solution (else no error control)
    assert np.abs(e).max() > 1e-4
    assert order == p or (name == "PrinceDormand853" and order == 8)


@pytest.mark.parametrize("name", list(TABLEAUS))
def test_explicit(name):
    a = TABLEAUS[name]()[0]
    assert np.all(np.triu(a) == 0.0)


def test_nystrom_68_order_conditions():
    """RungeKutta68 (Dormand, El-Mikkawy, Prince RKN 6(8)): the Nystrom quadrature conditions
    (Hairer, Norsett, Wanner I, II.14): for order p, velocity weights b' . c^k = 1/(k+1) for k < p
    and position weights b . c^k = 1/((k+1)(k+2)) for k < p - 1 - for the 8th-order solution and
    the embedded 6th-order one; the stage rows sum to c^2 / 2."""
    a, bb, ee, c, order = TABLEAUS["RungeKutta68"]()
    s = c.size
    b, bd = bb[:s], bb[s:]
    assert order == -6
    assert np.allclose(a.sum(axis=1), c**2 / 2.0, atol=1e-12)
    for k in range(8):
        assert bd @ c**k == pytest.approx(1.0 / (k + 1), abs=1e-13)
    for k in range(7):
        assert b @ c**k == pytest.approx(1.0 / ((k + 1) * (k + 2)), abs=1e-13)
    eh, ehd = b - ee[:s], bd - ee[s:]  # the embedded 6th-order weights
    for k in range(6):
        assert ehd @ c**k == pytest.approx(1.0 / (k + 1), abs=1e-12)
    for k in range(5):
        assert eh @ c**k == pytest.approx(1.0 / ((k + 1) * (k + 2)), abs=1e-12)
    assert np.abs(ee).max() > 1e-4
