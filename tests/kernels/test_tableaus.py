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
