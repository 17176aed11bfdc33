"""The corrector's Newton step (missionseq.solvers.linalg) against numpy/scipy dense references:
dense and sparse routes, minimum norm, tolerance weighting, ill-conditioned multiple shooting,
truncation, refusals, sparse and structured Jacobians through ``solve``."""
from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg

import missionseq.solvers.linalg as linalg
from missionseq.solvers import SolverError, Status, VarySpec, solve
from missionseq.solvers.linalg import SingularJacobian, factorize


def names(k: int, prefix: str) -> list[str]:
    return [f"{prefix}{i}" for i in range(k)]


def step(jac, tol, r, **kw) -> np.ndarray:
    m, n = jac.shape
    return -(factorize(jac, tol, names(n, "v"), names(m, "g"), residual=r, **kw) @ r)


def dense_qr_reference(jac, tol, r) -> np.ndarray:
    """numpy's dense QR (LAPACK) answer: inverse, minimum norm (QR of J^T) or weighted least squares."""
    m, n = jac.shape
    w = 1.0 / tol
    if m < n:  # J^T = Q R: delta = Q R^-T (-r), minimum norm
        q, rq = np.linalg.qr(jac.T)
        return q @ scipy.linalg.solve_triangular(rq.T, -r, lower=True)
    q, rq = np.linalg.qr(w[:, None] * jac)
    return scipy.linalg.solve_triangular(rq, q.T @ (-w * r))


def weighted_lstsq(jac, tol, r) -> np.ndarray:
    """numpy's minimum-norm least-squares solution of W J delta = -W r, W = diag(1/tol)."""
    w = 1.0 / tol
    return np.linalg.lstsq(w[:, None] * jac, -w * r, rcond=None)[0]


SHAPES = [(12, 12), (7, 15), (15, 7), (1, 5), (5, 1)]


@pytest.mark.parametrize("m,n", SHAPES)
def test_dense_step_is_numpys_solve_pinv_or_weighted_lstsq(m, n):
    rng = np.random.default_rng(m * 100 + n)
    jac = rng.standard_normal((m, n)) * 10.0 ** rng.uniform(-3, 3, size=(1, n))  # badly scaled columns
    tol = 10.0 ** rng.uniform(-6, -1, size=m)
    r = rng.standard_normal(m)
    got = step(jac, tol, r)
    if m == n:
        ref = np.linalg.solve(jac, -r)
    elif m < n:  # minimum norm: independent of the row weights
        ref = -np.linalg.pinv(jac) @ r
    else:
        ref = weighted_lstsq(jac, tol, r)
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12 * np.max(np.abs(ref)))


def test_overdetermined_step_weights_goals_by_their_tolerance():
    # two inconsistent goals on one variable: x = 1 (tol 1e-3) and x = 2 (tol 1): the weighted
    # least-squares answer is (1e6 * 1 + 1 * 2) / (1e6 + 1)
    jac = np.array([[1.0], [1.0]])
    r = np.array([0.0 - 1.0, 0.0 - 2.0])
    got = step(jac, np.array([1e-3, 1.0]), r)
    np.testing.assert_allclose(got, [(1e6 + 2.0) / (1e6 + 1.0)], rtol=1e-14)


def random_sparse(m, n, rng, density=0.15):
    a = sp.random(m, n, density=density, random_state=rng, data_rvs=rng.standard_normal, format="csr")
    for k in range(0, m, n):  # keep every row and column alive
        a = a + sp.eye(m, n, k=-k)
    return sp.csr_matrix(a)


@pytest.mark.parametrize("m,n", [(40, 40), (25, 60), (60, 25)])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_sparse_route_equals_dense_route(m, n, seed):
    rng = np.random.default_rng(seed)
    jac = random_sparse(m, n, rng) @ sp.diags(10.0 ** rng.uniform(-2, 2, n))
    tol = 10.0 ** rng.uniform(-6, -2, size=m)
    r = rng.standard_normal(m)
    op = factorize(jac, tol, names(n, "v"), names(m, "g"), residual=r, dense_max_entries=0)
    sparse_step = -(op @ r)
    assert op.conditioning["method"] == ("sparse-lu" if m == n else "sparse-augmented")
    dense_op = factorize(jac.toarray(), tol, names(n, "v"), names(m, "g"), residual=r)
    assert dense_op.conditioning["method"] == "dense-svd"
    dense_step = -(dense_op @ r)
    np.testing.assert_allclose(sparse_step, dense_step, rtol=0, atol=1e-10 * np.max(np.abs(dense_step)))
    np.testing.assert_allclose(dense_step, weighted_lstsq(jac.toarray(), tol, r), rtol=0,
                               atol=1e-10 * np.max(np.abs(dense_step)))
    if m == n:  # the inverse-iteration estimate matches the SVD of the same equilibrated matrix
        np.testing.assert_allclose(op.conditioning["sigma_min"], dense_op.conditioning["sigma_min"], rtol=1e-3)
        np.testing.assert_allclose(op.conditioning["sigma_max"], dense_op.conditioning["sigma_max"], rtol=1e-2)


def shooting_jacobian(segments: int, extra_rows: int, rng) -> sp.csr_matrix:
    """Multiple shooting: nodes x_0..x_N (6 each), continuity x_{k+1} - Phi_k x_k (6x6 STM blocks
    and identity blocks), boundary rows on x_0's position and x_N's position (and velocity rows
    with ``extra_rows > 0``; ``< 0`` drops final-position rows)."""
    n = 6 * (segments + 1)
    blocks_r, blocks_c, blocks_v = [], [], []

    def put(r0, c0, block):
        rr, cc = np.nonzero(np.ones_like(block, dtype=bool))
        blocks_r.append(rr + r0)
        blocks_c.append(cc + c0)
        blocks_v.append(block[rr, cc])

    for k in range(segments):
        phi = np.eye(6) + 0.15 * rng.standard_normal((6, 6))
        put(6 * k, 6 * k, -phi)
        put(6 * k, 6 * k + 6, np.eye(6))
    row = 6 * segments
    put(row, 0, np.eye(3))
    final = 3 + extra_rows
    if final > 0:
        put(row + 3, 6 * segments, np.eye(6)[:final])
    m = row + 3 + max(final, 0)
    r, c, v = (np.concatenate(x) for x in (blocks_r, blocks_c, blocks_v))
    keep = v != 0.0
    return sp.csr_matrix((v[keep], (r[keep], c[keep])), shape=(m, n))


@pytest.mark.parametrize("extra_rows", [0, -3, 3])
def test_multiple_shooting_2000_variables_sparse_without_dense_matrix(extra_rows, monkeypatch):
    rng = np.random.default_rng(20 + extra_rows)
    jac = shooting_jacobian(350, extra_rows, rng)
    m, n = jac.shape
    assert n == 2106 and m * n > linalg.DENSE_MAX_ENTRIES
    tol = np.full(m, 1e-6)
    r = rng.standard_normal(m)

    def no_dense(*args, **kwargs):
        raise AssertionError("the sparse route formed a dense matrix")

    with monkeypatch.context() as mp:
        for cls in (sp.csr_matrix, sp.csc_matrix, sp.coo_matrix, sp.lil_matrix, sp.dok_matrix, sp.bsr_matrix):
            mp.setattr(cls, "toarray", no_dense)
            mp.setattr(cls, "todense", no_dense)
        tracemalloc.start()
        try:
            op = factorize(jac, tol, names(n, "v"), names(m, "g"), residual=r)
            got = -(op @ r)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
    dense_bytes = 8 * m * n
    assert peak < 0.2 * dense_bytes, (peak, dense_bytes)  # a dense J alone would be 35 MB
    expected = {0: "sparse-lu", -3: "sparse-augmented", 3: "sparse-augmented"}[extra_rows]
    assert op.conditioning["method"] == expected and op.conditioning["fallback"] is None
    if m == n:  # numpy's dense LU
        ref = np.linalg.solve(jac.toarray(), -r)
    else:  # scipy's LSQR (converges to the minimum-norm weighted least-squares solution)
        w = 1.0 / tol
        ref = scipy.sparse.linalg.lsqr(sp.diags(w) @ jac, -w * r, atol=1e-15, btol=1e-15,
                                       iter_lim=20000)[0]
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10 * np.max(np.abs(ref)))
    if m > n:  # normal equations of the weighted problem: J^T W^2 (J delta + r) = 0
        assert np.max(np.abs(jac.T @ ((jac @ got + r) / tol ** 2))) < 1e-9 * np.max(np.abs(r / tol ** 2))


def test_solve_with_sparse_jacobian_of_2000_variables():
    rng = np.random.default_rng(5)
    jac = shooting_jacobian(350, -3, rng)  # underdetermined: minimum-norm step
    m, n = jac.shape
    c = rng.standard_normal(m)
    x0 = rng.standard_normal(n)
    res = solve(lambda x: jac @ x - c, [VarySpec(f"v{i}", x0[i]) for i in range(n)], np.full(m, 1e-9),
                jacobian=lambda x: jac)
    assert res.success and res.nit == 2 and res.nfev == 2 and res.njev == 1
    assert sp.issparse(res.jacobian) and res.conditioning["method"] == "sparse-augmented"
    # minimum-norm correction of x0 onto J x = c (scipy's LSQR)
    expected = x0 + scipy.sparse.linalg.lsqr(jac, c - jac @ x0, atol=1e-15, btol=1e-15, iter_lim=20000)[0]
    np.testing.assert_allclose(res.x, expected, rtol=0, atol=1e-9)


# --- ill-conditioned multiple shooting (issue 8, item 7) ---------------------------------------
def _rot(t):
    return np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])


FLYBY_GAIN = 3e10
ARCS = [_rot(0.4) @ np.diag([2.0, 0.5]), _rot(0.3) @ np.diag([FLYBY_GAIN, 1.0 / FLYBY_GAIN]) @ _rot(1.1),
        _rot(-0.5) @ np.diag([1.5, 1.0 / 1.5]), _rot(0.9)]
NONLINEAR = 0.3


def arc(k, x):
    """Arc k of the chain: linear map plus a sine term on the first two (pre-flyby) arcs."""
    return ARCS[k] @ x + (NONLINEAR * np.array([math.sin(x[1]), 0.0]) if k < 2 else 0.0)


def arc_jac(k, x):
    return ARCS[k] + (NONLINEAR * np.array([[0.0, math.cos(x[1])], [0.0, 0.0]]) if k < 2 else 0.0)


def flyby_chain():
    """Two-point boundary problem through a 'flyby' arc that stretches by 3e10 (and squeezes by
    1/3e10): nodes x_0..x_4 in the plane, continuity goals, x_0[0] and x_4[1] fixed. The root is the
    chain flown from (0.3, -0.2)."""
    k_arcs = len(ARCS)
    truth = [np.array([0.3, -0.2])]
    for k in range(k_arcs):
        truth.append(arc(k, truth[-1]))
    truth = np.concatenate(truth)

    def residual(z):
        x = z.reshape(k_arcs + 1, 2)
        out = [x[0, 0] - truth[0]]
        for k in range(k_arcs):
            out.extend(x[k + 1] - arc(k, x[k]))
        out.append(x[k_arcs, 1] - truth[-1])
        return np.array(out)

    def jacobian(z):
        x = z.reshape(k_arcs + 1, 2)
        jac = np.zeros((2 * k_arcs + 2, 2 * k_arcs + 2))
        jac[0, 0] = 1.0
        for k in range(k_arcs):
            jac[1 + 2 * k:3 + 2 * k, 2 * k:2 * k + 2] = -arc_jac(k, x[k])
            jac[1 + 2 * k:3 + 2 * k, 2 * k + 2:2 * k + 4] = np.eye(2)
        jac[-1, -1] = 1.0
        return jac

    # each goal's tolerance: 1e-9 relative to the size of the state it compares
    tol = 1e-9 * np.concatenate(([1.0], np.maximum(1.0, np.abs(truth[2:])), [1.0]))
    return truth, residual, jacobian, tol


def old_rank_rule_refuses(jac) -> float:
    """The pre-issue-8 test: equilibrated singular-value ratio (refused below RANK_RTOL = 1e-10)."""
    eq = jac / np.linalg.norm(jac, axis=1)[:, None]
    eq = eq / np.linalg.norm(eq, axis=0)[None, :]
    s = np.linalg.svd(eq, compute_uv=False)
    return s[-1] / s[0]


@pytest.mark.parametrize("route", ["dense", "sparse"])
def test_ill_conditioned_multiple_shooting_solves_to_its_tolerances(route, monkeypatch):
    truth, residual, jacobian, tol = flyby_chain()
    ratio = old_rank_rule_refuses(jacobian(truth))
    assert 1e-11 < ratio < 1e-10  # the old corrector refused this ("goals are not independent")
    if route == "sparse":
        monkeypatch.setattr(linalg, "DENSE_MAX_ENTRIES", 0)
        jac_fn = lambda z: sp.csr_matrix(jacobian(z))  # noqa: E731
    else:
        jac_fn = jacobian
    rng = np.random.default_rng(0)
    z0 = truth * (1.0 + 1e-3 * rng.standard_normal(truth.size))
    vs = [VarySpec(f"x{k}.{i}", z0[2 * k + i]) for k in range(len(ARCS) + 1) for i in range(2)]
    res = solve(residual, vs, tol, jacobian=jac_fn, max_iterations=10)
    assert res.success, res.message
    assert np.all(np.abs(res.fun) <= tol)
    cond = res.conditioning
    assert cond["method"] == ("dense-svd" if route == "dense" else "sparse-lu")
    assert cond["rank"] == truth.size and cond["truncated"] == 0
    assert 1e-11 < cond["ratio"] < 1e-10
    # the root is unique: every node is recovered (relative to its size) far below the goal tolerances
    np.testing.assert_allclose(res.x, truth, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("shape", ["under", "over"])
def test_ill_conditioned_non_square_steps_agree_dense_and_sparse(shape):
    truth, residual, jacobian, tol = flyby_chain()
    jac = jacobian(truth)
    if shape == "under":  # drop the final boundary goal: minimum-norm step
        jac, tol = jac[:-1], tol[:-1]
    else:  # one more goal on a node: weighted least squares
        extra = np.zeros((1, jac.shape[1]))
        extra[0, 4] = 1.0
        jac, tol = np.vstack([jac, extra]), np.append(tol, 1e-9)
    m, n = jac.shape
    r = 1e3 * tol * np.random.default_rng(4).standard_normal(m)
    dense = factorize(jac, tol, names(n, "v"), names(m, "g"), residual=r)
    sparse = factorize(sp.csr_matrix(jac), tol, names(n, "v"), names(m, "g"), residual=r, dense_max_entries=0)
    d, s_ = -(dense @ r), -(sparse @ r)
    assert sparse.conditioning["method"] == "sparse-augmented" and sparse.conditioning["fallback"] is None
    if shape == "under":
        assert dense.conditioning["ratio"] < 1e-10
        # both meet the linear model far inside the tolerances, and agree to the conditioning
        assert np.max(np.abs(jac @ d + r) / tol) < 1e-6 and np.max(np.abs(jac @ s_ + r) / tol) < 1e-6
        np.testing.assert_allclose(s_, d, rtol=0, atol=1e-6 * np.max(np.abs(d)))
    else:
        np.testing.assert_allclose(s_, d, rtol=0, atol=1e-12 * np.max(np.abs(d)))
        # numpy's lstsq on the unequilibrated W J agrees to its own accuracy (3e-9 here) and satisfies
        # the normal equations no better than the equilibrated step does
        ref = weighted_lstsq(jac, tol, r)
        np.testing.assert_allclose(d, ref, rtol=0, atol=1e-8 * np.max(np.abs(d)))
        wj = jac / tol[:, None]

        def normal_eq(x):
            return np.max(np.abs(wj.T @ (wj @ x + r / tol))) / np.max(np.abs(wj.T @ (r / tol)))
        assert normal_eq(d) <= max(normal_eq(ref), 1e-12)


def test_dense_conditioning_is_the_svd_of_the_weighted_equilibrated_jacobian():
    truth, residual, jacobian, tol = flyby_chain()
    jac = jacobian(truth)
    cond = factorize(jac, tol, names(10, "v"), names(10, "g")).conditioning
    b = jac / tol[:, None]
    b = b / np.linalg.norm(b, axis=1)[:, None]
    b = b / np.linalg.norm(b, axis=0)[None, :]
    s = np.linalg.svd(b, compute_uv=False)
    np.testing.assert_allclose(cond["sigma_max"], s[0], rtol=1e-6)
    # an SVD is backward stable: each singular value is exact to a few eps * sigma_max in absolute
    # terms, so sigma_min (4.5e-11 here, condition 3e10) carries only ~1e-5 relative accuracy and
    # two LAPACK builds differ by 2e-6 of it; compare it to that attainable accuracy
    np.testing.assert_allclose(cond["sigma_min"], s[-1], rtol=0, atol=16 * np.finfo(float).eps * s[0])
    assert cond["rank_tolerance"] == 1e-14 and cond["shape"] == [10, 10] and cond["estimated"] is False


# --- truncation and refusals ---------------------------------------------------------------
def test_consistent_rank_deficiency_is_truncated_to_the_minimum_norm_step():
    # goal 3 = goal 1 + goal 2 (consistent), three variables: rank 2 of 3
    a = np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 1.0], [1.0, 3.0, 1.0]])
    c = np.array([1.0, 2.0, 3.0])
    res = solve(lambda x: a @ x - c, [VarySpec(n, 0.0) for n in "xyz"], np.full(3, 1e-10),
                jacobian=lambda x: a)  # exact: finite differences leave a ~1e-13 singular value
    assert res.success and res.nit == 2
    assert res.conditioning["rank"] == 2 and res.conditioning["truncated"] == 1
    np.testing.assert_allclose(res.x, np.linalg.pinv(a) @ c, atol=1e-10)  # numpy's minimum norm


def test_inconsistent_rank_deficiency_is_refused_naming_the_goals():
    a = np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 1.0], [1.0, 3.0, 1.0]])
    c = np.array([1.0, 2.0, 4.0])  # goal 3 contradicts goals 1 + 2
    res = solve(lambda x: a @ x - c, [VarySpec(n, 0.0) for n in "xyz"], np.full(3, 1e-10),
                goal_names=("A", "B", "C"), jacobian=lambda x: a)
    assert res.status is Status.SINGULAR_JACOBIAN
    assert "RankTolerance" in res.message and "cannot be moved independently" in res.message
    assert res.conditioning["truncated"] == 1


def test_duplicate_goals_are_refused_even_when_consistent():
    # more variables than goals, so only the goals' independence matters
    res = solve(lambda x: np.array([x[0] + x[1] - 1.0, x[0] + x[1] - 1.0, x[2] + x[3]]),
                [VarySpec(n, 0.0) for n in "xyzw"], np.full(3, 1e-9), goal_names=("sum", "sum#2", "zw"))
    assert res.status is Status.SINGULAR_JACOBIAN
    assert "'sum', 'sum#2'" in res.message and "not independent" in res.message


def test_structural_refusals_on_the_sparse_route_name_goals_and_variables():
    m = n = 600
    base = sp.identity(n, format="lil")
    dead_row = base.copy()
    dead_row[7, 7] = 0.0
    dead_row[8, 7] = 1.0  # variable 7 still moves goal 8
    with pytest.raises(SingularJacobian, match="'g7' do not depend on any variable"):
        factorize(sp.csr_matrix(dead_row), np.ones(m), names(n, "v"), names(m, "g"))
    twin = base.copy()
    twin[5, 9] = 1.0
    twin[9, 9] = 0.0  # columns 5 and 9 equal
    twin[9, 3] = 1.0  # goal 9 still depends on a variable
    with pytest.raises(SingularJacobian, match="variables 'v5', 'v9' cannot be moved independently"):
        factorize(sp.csr_matrix(twin), np.ones(m), names(n, "v"), names(m, "g"))


@pytest.mark.parametrize("sparse", [False, True])
def test_parallel_columns_found_among_many_and_near_parallel_ones_solved(sparse):
    rng = np.random.default_rng(9)
    n = 400
    a = np.eye(n) + 0.3 * rng.standard_normal((n, n)) * (rng.random((n, n)) < 0.01)
    twin = a.copy()
    twin[:, 311] = -2.5 * twin[:, 17]  # a scaled, negated copy: parallel
    mat = sp.csr_matrix(twin) if sparse else twin
    with pytest.raises(SingularJacobian, match="'v17', 'v311' cannot be moved independently"):
        factorize(mat, np.ones(n), names(n, "v"), names(n, "g"), dense_max_entries=0 if sparse else None)
    # nearly parallel (pair ratio ~5e-10): ill-conditioned, not singular, and the step is exact
    near = a.copy()
    near[:, 311] = a[:, 17] + 1e-9 * rng.standard_normal(n)
    r = rng.standard_normal(n)
    op = factorize(sp.csr_matrix(near) if sparse else near, np.ones(n), names(n, "v"), names(n, "g"),
                   residual=r, dense_max_entries=0 if sparse else None)
    delta = -(op @ r)
    np.testing.assert_allclose(near @ delta, -r, atol=1e-5 * np.max(np.abs(r)))
    assert op.conditioning["ratio"] < 1e-8


def test_sparse_singular_lu_falls_back_to_lsmr_and_refuses_when_goals_conflict():
    m = n = 600
    a = sp.lil_matrix(sp.identity(n))
    a[:3, 3] = 1.0
    a[3, :4] = [1.0, 1.0, 1.0, 3.0]  # row 3 = rows 0 + 1 + 2: exactly singular, no parallel pair
    a = sp.csr_matrix(a)
    r = np.ones(m)
    with pytest.raises(SingularJacobian, match="numerically rank deficient") as info:
        factorize(a, np.full(m, 1e-6), names(n, "v"), names(m, "g"), residual=r)
    assert info.value.conditioning["method"] == "sparse-lsmr"
    r[3] = 3.0  # consistent: the LSMR step meets every goal
    op = factorize(a, np.full(m, 1e-6), names(n, "v"), names(m, "g"), residual=r)
    delta = -(op @ r)
    assert op.conditioning["method"] == "sparse-lsmr" and op.conditioning["fallback"]
    np.testing.assert_allclose(a @ delta, -r, atol=1e-9)
    np.testing.assert_allclose(delta, -np.linalg.pinv(a.toarray()) @ r, atol=1e-9)


# --- sparse / structured Jacobians through solve ---------------------------------------------
def circle_line(x):
    return np.array([x[0] ** 2 + x[1] ** 2 - 4.0, x[1] - 0.5 * x[0] - 1.0])


def circle_line_jac(x):
    return np.array([[2 * x[0], 2 * x[1]], [-0.5, 1.0]])


@pytest.mark.parametrize("fmt", ["csr", "csc", "coo", "lil", "dok", "bsr", "array"])
@pytest.mark.parametrize("algorithm", ["NewtonRaphson", "Broyden", "ModifiedBroyden"])
def test_sparse_jacobian_in_any_format_gives_the_dense_iterates(fmt, algorithm):
    def jac(x):
        dense = circle_line_jac(x)
        return sp.coo_array(dense).asformat(fmt) if fmt == "array" else sp.coo_matrix(dense).asformat(fmt)

    vs = [VarySpec("x", 0.5), VarySpec("y", 1.5)]
    dense = solve(circle_line, vs, np.full(2, 1e-12), jacobian=circle_line_jac, algorithm=algorithm)
    sparse = solve(circle_line, vs, np.full(2, 1e-12), jacobian=jac, algorithm=algorithm)
    assert sparse.success and sparse.nit == dense.nit
    np.testing.assert_allclose(sparse.x, [1.2, 1.6], atol=1e-12)
    for a, b in zip(dense.history, sparse.history):
        np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-14)


def test_structure_values_and_nonzeros_outside_the_structure():
    rows, cols = np.array([0, 0, 1, 1]), np.array([1, 0, 0, 1])  # any order
    vs = [VarySpec("x", 0.5), VarySpec("y", 1.5)]

    def values(x):
        j = circle_line_jac(x)
        return j[rows, cols]

    res = solve(circle_line, vs, np.full(2, 1e-12), jacobian=values, jacobian_structure=(rows, cols))
    assert res.success and sp.issparse(res.jacobian)
    np.testing.assert_allclose(res.x, [1.2, 1.6], atol=1e-12)
    # the second goal declared to depend on y only: -0.5 at (1, 0) is outside
    with pytest.raises(SolverError, match="goal 'goal 2', variable 'x', outside jacobian_structure"):
        solve(circle_line, vs, np.full(2, 1e-12), jacobian=circle_line_jac,
              jacobian_structure=([0, 0, 1], [0, 1, 1]))
    with pytest.raises(SolverError, match="outside jacobian_structure"):
        solve(circle_line, vs, np.full(2, 1e-12), jacobian=lambda x: sp.csr_matrix(circle_line_jac(x)),
              jacobian_structure=([0, 0, 1], [0, 1, 1]))


@pytest.mark.parametrize("structure,fragment", [
    (([0, 1], [0]), "2 rows but 1 cols"),
    (([0, 2], [0, 1]), r"rows must lie in \[0, 1\]"),
    (([0, 1], [0, -1]), r"cols must lie in \[0, 1\]"),
    (([0.5, 1], [0, 1]), "integers"),
    (([0, 0], [1, 1]), "twice"),
    ((1, 2, 3), "pair"),
])
def test_bad_structure_is_a_clear_error(structure, fragment):
    with pytest.raises(SolverError, match=fragment):
        solve(circle_line, [VarySpec("x", 0.5), VarySpec("y", 1.5)], np.full(2, 1e-9),
              jacobian=circle_line_jac, jacobian_structure=structure)


def test_finite_differences_reduced_to_a_structure():
    # goal 2 is y - x/2 - 1: declaring it independent of x drops that column entry, so the
    # corrector sees [[2x, 2y], [0, 1]] and still converges (more slowly) to the same root
    vs = [VarySpec("x", 0.5), VarySpec("y", 1.5)]
    full = solve(circle_line, vs, np.full(2, 1e-10), jacobian_structure=([0, 0, 1, 1], [0, 1, 0, 1]))
    plain = solve(circle_line, vs, np.full(2, 1e-10))
    assert full.success and sp.issparse(full.jacobian) and full.nit == plain.nit
    # the sparse and dense steps round differently (by ~1e-16 in the iterate, LAPACK-build
    # dependent), so the final finite differences agree to their rounding (~1e-11), not bit for bit
    np.testing.assert_allclose(full.jacobian.toarray(), plain.jacobian, rtol=1e-10, atol=0)
    partial = solve(circle_line, vs, np.full(2, 1e-10), jacobian_structure=([0, 0, 1], [0, 1, 1]),
                    max_iterations=60)
    assert partial.success
    np.testing.assert_allclose(partial.x, [1.2, 1.6], atol=1e-9)
    assert partial.jacobian[1, 0] == 0.0


def test_bad_rank_tolerance_and_jacobian_shape_are_errors():
    vs = [VarySpec("x", 0.5), VarySpec("y", 1.5)]
    for bad in (0.0, -1e-3, 2.0, math.nan, "big"):
        with pytest.raises(SolverError, match="RankTolerance") as info:
            solve(circle_line, vs, np.full(2, 1e-9), rank_tolerance=bad)
        assert info.value.name == "RankTolerance"
    with pytest.raises(SolverError, match="sparse matrix of shape"):
        solve(circle_line, vs, np.full(2, 1e-9), jacobian=lambda x: sp.identity(3))


def test_rank_tolerance_truncates_a_weak_direction():
    # singular values 1, 1, 1e-9 in random orthogonal bases (no pair of rows/columns is parallel):
    # kept at the default 1e-14, dropped at 1e-6
    rng = np.random.default_rng(11)
    q1, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    q2, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    a = q1 @ np.diag([1.0, 1.0, 1e-9]) @ q2.T
    vs, gs = ["x", "y", "z"], ["g1", "g2", "g3"]
    r = np.array([1.0, -0.5, 0.25])
    full = factorize(a, np.ones(3), vs, gs, residual=r)
    assert full.conditioning["truncated"] == 0 and full.conditioning["ratio"] < 1e-8
    np.testing.assert_allclose(-(full @ r), np.linalg.solve(a, -r), rtol=1e-6)
    # truncated, and the residual has a component along the dropped direction: refused
    with pytest.raises(SingularJacobian, match="RankTolerance = 1e-06"):
        factorize(a, np.full(3, 1e-3), vs, gs, residual=r, rank_tolerance=1e-6)
    # a residual in the range of the kept directions: the truncated (pinv with rcond) step
    r_ok = a @ np.array([0.3, -0.1, 0.2])
    r_ok -= q1[:, 2] * (q1[:, 2] @ r_ok)
    trunc = factorize(a, np.full(3, 1e-3), vs, gs, residual=r_ok, rank_tolerance=1e-6)
    assert trunc.conditioning["truncated"] == 1 and trunc.conditioning["rank"] == 2
    np.testing.assert_allclose(-(trunc @ r_ok), -np.linalg.pinv(a, rcond=1e-6) @ r_ok, atol=1e-12)


# --- finite differences grouped by a structure (Curtis-Powell-Reid) ---------------------------
def nonlinear_shooting(segments: int):
    """Nodes x_0..x_N in R^6, x_{k+1} = Phi_k x_k + 0.01 sin(x_k); x_0 and x_N's first 3 fixed."""
    rng = np.random.default_rng(42)
    phis = [np.eye(6) + 0.15 * rng.standard_normal((6, 6)) for _ in range(segments)]
    x0_true = rng.standard_normal(6)
    truth = [x0_true]
    for phi in phis:
        truth.append(phi @ truth[-1] + 0.01 * np.sin(truth[-1]))
    truth = np.concatenate(truth)

    def residual(z):
        x = z.reshape(segments + 1, 6)
        out = [x[0, :3] - truth[:3]]
        out += [x[k + 1] - phis[k] @ x[k] - 0.01 * np.sin(x[k]) for k in range(segments)]
        out.append(x[segments, :3] - truth[6 * segments:6 * segments + 3])
        return np.concatenate(out)

    rows, cols = [np.arange(3)], [np.arange(3)]
    for k in range(segments):
        r, c = np.meshgrid(3 + 6 * k + np.arange(6), 6 * k + np.arange(12), indexing="ij")
        rows.append(r.ravel())
        cols.append(c.ravel())
    rows.append(3 + 6 * segments + np.arange(3))
    cols.append(6 * segments + np.arange(3))
    structure = (np.concatenate(rows), np.concatenate(cols))
    return truth, residual, structure


@pytest.mark.parametrize("method,per_group", [("ForwardDifference", 1), ("CentralDifference", 2)])
def test_grouped_finite_differences_equal_plain_ones_with_far_fewer_passes(method, per_group):
    segments = 25
    truth, residual, structure = nonlinear_shooting(segments)
    n = truth.size  # 156 variables, 156 goals
    rng = np.random.default_rng(1)
    start = truth + 1e-2 * rng.standard_normal(n)
    vs = [VarySpec(f"v{i}", start[i], perturbation=1e-6) for i in range(n)]
    tol = np.full(n, 1e-10)
    grouped = solve(residual, vs, tol, derivative_method=method, jacobian_structure=structure)
    plain = solve(residual, vs, tol, derivative_method=method)
    assert grouped.success and plain.success and grouped.nit == plain.nit
    np.testing.assert_allclose(grouped.x, truth, atol=1e-9)
    # the same perturbations read from grouped passes: identical derivatives at the structure
    g0 = grouped.history[0].jacobian.toarray()
    p0 = plain.history[0].jacobian
    mask = np.zeros_like(p0, dtype=bool)
    mask[structure] = True
    np.testing.assert_array_equal(g0[mask], p0[mask])
    assert np.all(p0[~mask] == 0.0) and np.all(g0[~mask] == 0.0)
    # 12 columns touch each continuity row (nodes k and k+1): 12 groups instead of 156 variables
    from missionseq.solvers.finite_difference import column_groups
    groups = column_groups(structure, n, n)
    assert len(groups) == 12
    corrections = grouped.nit - 1
    assert grouped.nfev == grouped.nit + corrections * per_group * 12
    assert plain.nfev == plain.nit + corrections * per_group * n


def test_grouping_is_skipped_when_it_saves_little():
    from missionseq.solvers.finite_difference import column_groups
    rows, cols = np.nonzero(np.ones((3, 4)))
    assert column_groups((rows, cols), 3, 4) is None  # dense: every column in its own group
    rows, cols = np.arange(5), np.arange(5)
    assert [g.tolist() for g in column_groups((rows, cols), 5, 5)] == [[0, 1, 2, 3, 4]]
