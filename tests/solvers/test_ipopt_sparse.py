"""IPOPT with a declared constraint-Jacobian structure: same optima as dense, IPOPT told the
sparsity (its own "Number of nonzeros" report), sparse and value-vector Jacobians, clear errors."""
from __future__ import annotations

import re

import numpy as np
import pytest
import scipy.sparse as sp

from missionseq.solvers import SolverError, VarySpec, optimize

# --- a sparse equality-constrained QP with a closed-form optimum -------------------------------
N, M = 60, 20
RNG = np.random.default_rng(0)
A = RNG.standard_normal(N)
D = RNG.standard_normal(M)
ROWS = np.array([j for j in range(M) for c in range(3 * j, 3 * j + 4) if c < N])
COLS = np.array([c for j in range(M) for c in range(3 * j, 3 * j + 4) if c < N])
C = sp.csr_matrix((1.0 + 0.1 * np.arange(ROWS.size), (ROWS, COLS)), shape=(M, N))
CD = C.toarray()
#: argmin |x - a|^2 s.t. C x = d  =  a - C^T (C C^T)^-1 (C a - d)  (Lagrange; numpy's dense solve)
X_STAR = A - CD.T @ np.linalg.solve(CD @ CD.T, CD @ A - D)


def qp(x):
    return float(np.sum((x - A) ** 2)), C @ x


def qp_vars():
    return [VarySpec(f"x{i}", 0.0) for i in range(N)]


def ipopt_nonzeros(path) -> int:
    text = path.read_text()
    eq = int(re.search(r"Number of nonzeros in equality constraint Jacobian\.*:\s*(\d+)", text).group(1))
    ineq = int(re.search(r"Number of nonzeros in inequality constraint Jacobian\.*:\s*(\d+)", text).group(1))
    return eq + ineq


def logged(tmp_path, name):
    path = tmp_path / f"{name}.out"
    return path, {"output_file": str(path), "file_print_level": 5}


@pytest.mark.parametrize("form", ["sparse", "values", "dense-with-structure"])
def test_structure_gives_the_dense_optimum_and_ipopt_sees_nnz(form, tmp_path):
    def gradient(x):
        jac = {"sparse": C, "values": np.asarray(C[ROWS, COLS]).ravel(), "dense-with-structure": CD}[form]
        return 2.0 * (x - A), jac

    dense_log, dense_opts = logged(tmp_path, "dense")
    dense = optimize(qp, qp_vars(), ["="] * M, D, gradient=lambda x: (2.0 * (x - A), CD), options=dense_opts)
    sparse_log, sparse_opts = logged(tmp_path, "sparse")
    sparse = optimize(qp, qp_vars(), ["="] * M, D, gradient=gradient, jacobian_structure=(ROWS, COLS),
                      options=sparse_opts)
    assert dense.success and sparse.success
    np.testing.assert_allclose(dense.x, X_STAR, atol=1e-9)
    np.testing.assert_allclose(sparse.x, X_STAR, atol=1e-9)
    np.testing.assert_allclose(sparse.multipliers, dense.multipliers, atol=1e-7)
    assert ipopt_nonzeros(dense_log) == M * N
    assert ipopt_nonzeros(sparse_log) == ROWS.size == 79


def test_sparse_jacobian_without_structure_is_given_to_ipopt_dense(tmp_path):
    log, opts = logged(tmp_path, "nostructure")
    res = optimize(qp, qp_vars(), ["="] * M, D, gradient=lambda x: (2.0 * (x - A), C.tocoo()), options=opts)
    assert res.success
    np.testing.assert_allclose(res.x, X_STAR, atol=1e-9)
    assert ipopt_nonzeros(log) == M * N


def test_finite_differences_with_a_structure(tmp_path):
    log, opts = logged(tmp_path, "fd")
    res = optimize(qp, qp_vars(), ["="] * M, D, derivative_method="CentralDifference",
                   jacobian_structure=(ROWS, COLS), options=opts)
    assert res.success
    np.testing.assert_allclose(res.x, X_STAR, atol=1e-7)  # central differences: exact on a QP
    assert ipopt_nonzeros(log) == ROWS.size


def test_jacobianstructure_is_what_cyipopt_asks_for(monkeypatch):
    import cyipopt

    real = cyipopt.Problem
    seen = {"structure_calls": 0, "value_lengths": set()}

    def recording(*args, problem_obj, **kwargs):
        structure, values = problem_obj.jacobianstructure, problem_obj.jacobian

        def counted_structure():
            seen["structure_calls"] += 1
            return structure()

        def sized_values(s):
            out = values(s)
            seen["value_lengths"].add(len(out))
            return out

        problem_obj.jacobianstructure = counted_structure
        problem_obj.jacobian = sized_values
        return real(*args, problem_obj=problem_obj, **kwargs)

    monkeypatch.setattr(cyipopt, "Problem", recording)
    res = optimize(qp, qp_vars(), ["="] * M, D, gradient=lambda x: (2.0 * (x - A), C),
                   jacobian_structure=(ROWS, COLS))
    assert res.success
    assert seen["structure_calls"] >= 1 and seen["value_lengths"] == {ROWS.size}


# --- HS071 (Hock & Schittkowski problem 71), structure listed in a shuffled order ---------------
HS071_X = np.array([1.00000000, 4.74299963, 3.82114998, 1.37940829])
HS071_F = 17.0140173


def hs071(x):
    return x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2], np.array([np.prod(x), x @ x])


def hs071_jac(x):
    return np.array([[x[1] * x[2] * x[3], x[0] * x[2] * x[3], x[0] * x[1] * x[3], x[0] * x[1] * x[2]],
                     2.0 * x])


def hs071_grad_f(x):
    return np.array([x[3] * (2 * x[0] + x[1] + x[2]), x[0] * x[3], x[0] * x[3] + 1.0, x[0] * (x[0] + x[1] + x[2])])


def test_hs071_with_a_shuffled_structure_matches_the_dense_run_and_the_known_optimum():
    perm = np.random.default_rng(3).permutation(8)
    rows, cols = np.repeat([0, 1], 4)[perm], np.tile(np.arange(4), 2)[perm]
    vs = [VarySpec(f"x{i + 1}", v, lower=1.0, upper=5.0) for i, v in enumerate([1.0, 5.0, 5.0, 1.0])]
    dense = optimize(hs071, vs, [">=", "="], [25.0, 40.0], gradient=lambda x: (hs071_grad_f(x), hs071_jac(x)))
    values = optimize(hs071, vs, [">=", "="], [25.0, 40.0], jacobian_structure=(rows, cols),
                      gradient=lambda x: (hs071_grad_f(x), hs071_jac(x)[rows, cols]))
    for res in (dense, values):
        assert res.success
        np.testing.assert_allclose(res.x, HS071_X, atol=1e-7)
        np.testing.assert_allclose(res.fun, HS071_F, atol=1e-6)
    np.testing.assert_allclose(values.x, dense.x, atol=1e-9)
    assert values.nit == dense.nit


def test_structure_errors_are_clear():
    with pytest.raises(SolverError, match="constraint 3.*outside jacobian_structure"):
        optimize(qp, qp_vars(), ["="] * M, D, gradient=lambda x: (2.0 * (x - A), CD),
                 jacobian_structure=(ROWS[ROWS != 2], COLS[ROWS != 2]))
    with pytest.raises(SolverError, match="rows must lie in"):
        optimize(qp, qp_vars(), ["="] * M, D, jacobian_structure=(ROWS + 1, COLS))
    with pytest.raises(SolverError, match="sparse matrix of shape"):
        optimize(qp, qp_vars(), ["="] * M, D, gradient=lambda x: (2.0 * (x - A), C[:5]),
                 jacobian_structure=(ROWS, COLS))
