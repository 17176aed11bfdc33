"""The corrector's linear algebra: the Newton step ``delta = -H r`` of a (dense or sparse) Jacobian,
or the reason it cannot be taken.

GMAT (``DifferentialCorrector::InvertJacobian``) inverts square Jacobians and uses the
normal-equations pseudo-inverse for non-square ones; it throws when the inversion fails. Here:

* **Scaling.** Each goal row is divided by its tolerance (``W = diag(1/tol)``: goals in units of
  "how far from met"), and the matrix is equilibrated: rows by their norms (only when
  ``m <= n``: for more goals than variables the tolerance weights *are* the least-squares
  weights) and columns by their norms ``D``. Variables are GMAT's scaled variables. The
  equilibrated matrix is ``A = R W J D``.
* **Dense route** (``m * n <= DENSE_MAX_ENTRIES``): the SVD of ``A``. Singular values below
  ``rank_tolerance * sigma_max`` are truncated. The step is the minimum-norm (in scaled variables)
  solution of the kept equations ``Sigma_k V_k^T D^-1 delta = U_k^T b`` (``b = -R W r``); for a
  full-rank Jacobian this is exactly the inverse (square), the tolerance-weighted least-squares
  step (more goals) or the minimum-norm step (more variables).
* **Sparse route** (a ``scipy.sparse`` Jacobian with ``m * n > DENSE_MAX_ENTRIES``): no dense
  ``m x n`` matrix is formed. Square: sparse LU (``splu``) of ``A``. More variables than goals: LU
  of the augmented system ``[[alpha I, A'^T], [A', 0]]`` (``A' = R W J``, no column
  equilibration, so the step stays minimum-norm in scaled variables). More goals than variables:
  LU of ``[[alpha I, A], [A^T, 0]]`` (weighted least squares). ``alpha = sqrt(rank_tolerance) *
  sigma_max`` keeps the augmented matrix's condition number near ``kappa(A)`` instead of
  ``kappa(A)^2``. Two steps of iterative refinement follow. ``sigma_max`` (ARPACK ``svds``) and
  ``sigma_min`` (inverse iteration with the LU factors) are estimates. If the LU is exactly singular
  or the estimated ratio is below ``rank_tolerance``, the fallback is LSMR on ``R W J`` (no column
  equilibration; ``atol = btol = LSMR_TOL``, ``conlim = 1 / rank_tolerance``), whose ``x0 = 0``
  iterates converge to the minimum-norm (in scaled variables) least-squares solution.
* **Refusal.** Structurally singular Jacobians are refused with a message naming the variables or
  goals: a non-finite entry; all zero; a zero goal row; a zero variable column when ``n <= m``; two
  parallel variable columns when ``n <= m``; two parallel goal rows when ``m <= n`` ("parallel":
  the 2 x 2 singular-value ratio of the normalised pair is below ``rank_tolerance``). A Jacobian
  that is rank deficient only numerically (truncated singular values) is refused when the
  truncated step cannot meet the goals in the linear model (``|r + J delta| > tol`` for a goal);
  otherwise the truncated step is taken and reported.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

#: A column (or row) whose norm is below this fraction of the largest is treated as zero.
ZERO_RTOL = 1e-12
#: Default truncation tolerance: singular values of the equilibrated Jacobian below this fraction
#: of the largest are dropped (the DifferentialCorrector field ``RankTolerance``).
DEFAULT_RANK_TOLERANCE = 1e-14
#: Jacobians with at most this many entries (m * n) use the dense SVD route, even when sparse.
DENSE_MAX_ENTRIES = 250_000
#: LSMR's ``atol`` and ``btol`` on the sparse fallback.
LSMR_TOL = 1e-12


class SingularJacobian(Exception):
    """Internal signal: the Newton step cannot be taken; ``str(self)`` says why."""

    def __init__(self, message: str, conditioning: Mapping[str, object] | None = None) -> None:
        super().__init__(message)
        self.conditioning = dict(conditioning) if conditioning else None


def _quote(names: Sequence[str]) -> str:
    return ", ".join(f"'{n}'" for n in names)


def check_rank_tolerance(value: float) -> float:
    """``value`` as a float if it is a valid rank tolerance (0 < value <= 1), else ValueError."""
    try:
        tau = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"RankTolerance must be a number in (0, 1] (got {value!r})") from None
    if not (math.isfinite(tau) and 0.0 < tau <= 1.0):
        raise ValueError(f"RankTolerance must be a number in (0, 1] (got {value!r})")
    return tau


@dataclass
class StepOperator:
    """The Newton step of one Jacobian: ``delta = -(op @ r)`` in scaled variables.

    ``op @ r`` applies ``H`` (dense: the explicit ``n x m`` matrix plus one step of iterative
    refinement, ``y += H (r - J y)``; sparse: the LU factors or LSMR). ``conditioning`` describes
    the factorisation (see :func:`factorize`).
    """

    n: int
    m: int
    conditioning: dict
    _h: np.ndarray | None = None
    _apply: object = None
    _jac: object = field(default=None, repr=False)

    def __matmul__(self, r: np.ndarray) -> np.ndarray:
        r = np.asarray(r, dtype=float)
        if self._h is not None:  # one step of iterative refinement: y += H (r - J y)
            y = self._h @ r
            return y + self._h @ (r - self._jac @ y)
        return self._apply(r)

    def matrix(self) -> np.ndarray:
        """The dense ``H`` (n, m). Only for the dense route (Broyden's inverse update needs it)."""
        if self._h is None:
            raise ValueError("the sparse route has no explicit inverse")
        return self._h


# --------------------------------------------------------------------------------------------
# checks shared by both routes
# --------------------------------------------------------------------------------------------
def _norms(b, axis: int) -> np.ndarray:
    if sp.issparse(b):
        return np.sqrt(np.asarray(abs(b).power(2).sum(axis=axis), dtype=float).ravel())
    return np.linalg.norm(b, axis=axis)


def _parallel_pairs(mat, names: Sequence[str], tau: float) -> list[str] | None:
    """Names of the first pair of rows of ``mat`` (unit-norm rows) that are parallel, or None.

    "Parallel": ``|a - sign b| <= tau |a + sign b|``, i.e. the 2 x 2 singular-value ratio of the pair
    (``|a -+ b| / sqrt2`` and ``|a +- b| / sqrt2``) is below ``tau``. Candidates come from one
    random projection ``h = mat @ rho`` (``|rho| = 1``): a parallel pair has
    ``||h_a| - |h_b|| <= |a -+ b| <= 2 tau``, so sorting ``|h|`` finds every such pair in
    O(nnz + k log k) without forming a Gram matrix; candidates are then verified exactly.
    """
    k = mat.shape[0]
    if k < 2:
        return None
    if sp.issparse(mat):
        mat = sp.csr_matrix(mat)
    rho = np.random.default_rng(2468).standard_normal(mat.shape[1])
    rho /= np.linalg.norm(rho)
    h = np.abs(np.asarray(mat @ rho, dtype=float).ravel())
    order = np.argsort(h, kind="stable")
    hs = h[order]
    window = 2.0 * tau + 1e-12
    close = np.flatnonzero(np.diff(hs) <= window)
    if close.size == 0:
        return None

    def pair_norms(i, j):
        ra, rb = mat[i], mat[j]
        if sp.issparse(mat):
            sign = 1.0 if float(ra.multiply(rb).sum()) >= 0.0 else -1.0
            return float(spla.norm(ra - sign * rb)), float(spla.norm(ra + sign * rb))
        sign = 1.0 if float(ra @ rb) >= 0.0 else -1.0
        return float(np.linalg.norm(ra - sign * rb)), float(np.linalg.norm(ra + sign * rb))

    start = None
    for pos in range(close.size):  # runs of consecutive candidates
        lo = close[pos] if start is None else start
        if pos + 1 < close.size and close[pos + 1] == close[pos] + 1:
            start = lo
            continue
        start = None
        run = order[lo:close[pos] + 2]
        for x in range(len(run)):
            for y in range(x + 1, len(run)):
                if hs[lo + y] - hs[lo + x] > window:
                    break
                dn, sn = pair_norms(run[x], run[y])
                if dn <= tau * sn:
                    a, b = sorted((int(run[x]), int(run[y])))
                    return [names[a], names[b]]
    return None


def _structural(b, tol_names: tuple[Sequence[str], Sequence[str]], tau: float):
    """Refusals that need no factorisation; returns (columns kept, row norms, column norms)."""
    variable_names, goal_names = tol_names
    m, n = b.shape
    data = b.data if sp.issparse(b) else b
    if not np.all(np.isfinite(data)):
        raise SingularJacobian("the Jacobian contains non-finite values")
    if data.size == 0 or np.max(np.abs(data)) == 0.0:
        raise SingularJacobian(f"the goals do not depend on any of the variables {_quote(variable_names)}")
    col, row = _norms(b, 0), _norms(b, 1)
    dead_cols = col <= ZERO_RTOL * col.max()
    if np.any(dead_cols) and n <= m:
        raise SingularJacobian(f"the goals do not depend on the variable(s) "
                               f"{_quote([variable_names[j] for j in np.flatnonzero(dead_cols)])}")
    dead_rows = row <= ZERO_RTOL * row.max()
    if np.any(dead_rows):
        raise SingularJacobian(f"the goal(s) {_quote([goal_names[i] for i in np.flatnonzero(dead_rows)])} "
                               f"do not depend on any variable")
    keep = np.flatnonzero(~dead_cols)  # more variables than goals: a free variable is harmless
    return keep, row, col


def _check_parallel(b, keep, row, col, variable_names, goal_names, tau: float) -> None:
    m, n = b.shape
    if n <= m:
        cols = (b.T if not sp.issparse(b) else sp.csr_matrix(b.T))
        unit = (sp.diags(1.0 / col) @ cols) if sp.issparse(cols) else cols / col[:, None]
        pair = _parallel_pairs(unit, variable_names, tau)
        if pair:
            raise SingularJacobian(f"the variables {_quote(pair)} cannot be moved independently: one "
                                   f"combination of them does not change the goals")
    if m <= n:
        sub = b[:, keep] if len(keep) < n else b
        rn = _norms(sub, 1)
        unit = (sp.diags(1.0 / rn) @ sp.csr_matrix(sub)) if sp.issparse(sub) else sub / rn[:, None]
        pair = _parallel_pairs(unit, goal_names, tau)
        if pair:
            raise SingularJacobian(f"the goals {_quote(pair)} are not independent: the variables cannot "
                                   f"meet them separately")


def _inconsistent(jac, delta, r, tol) -> np.ndarray:
    """Goals the linear model ``r + J delta`` still misses by more than their tolerance."""
    lin = r + (jac @ delta)
    return np.flatnonzero(np.abs(lin) > tol)


# --------------------------------------------------------------------------------------------
# dense route
# --------------------------------------------------------------------------------------------
def _dense(jac: np.ndarray, tol, r, variable_names, goal_names, tau) -> StepOperator:
    m, n = jac.shape
    w = 1.0 / tol
    b = jac * w[:, None]
    keep, row, col = _structural(b, (variable_names, goal_names), tau)
    _check_parallel(b, keep, row, col, variable_names, goal_names, tau)
    bk = b[:, keep]
    nk = len(keep)
    rr = 1.0 / _norms(bk, 1) if m <= nk else np.ones(m)
    d = 1.0 / _norms(rr[:, None] * bk, 0)
    a = rr[:, None] * bk * d[None, :]
    u, s, vt = np.linalg.svd(a, full_matrices=False)
    kmax = min(m, nk)
    k = int(np.sum(s > tau * s[0]))
    cond = {"method": "dense-svd", "sigma_max": float(s[0]), "sigma_min": float(s[-1]),
            "ratio": float(s[-1] / s[0]), "rank": k, "truncated": kmax - k, "rank_tolerance": tau,
            "shape": [m, n], "estimated": False}
    # minimum-norm delta of  Sigma_k V_k^T D^-1 delta = U_k^T b:  M = D^-1 V_k = QR,
    # delta = Q R^-T Sigma_k^-1 U_k^T b, so G = Q R^-T Sigma_k^-1 U_k^T and H = G diag(rr w)
    if k == nk:  # M is square and invertible: delta = D V Sigma^-1 U^T b, no QR needed
        g = (d[:, None] * vt.T) @ (u / s).T
    else:
        mmat = vt[:k].T / d[:, None]
        q, rq = np.linalg.qr(mmat)
        g = q @ scipy.linalg.solve_triangular(rq.T, (u[:, :k] / s[:k]).T, lower=True)
    h = np.zeros((n, m))
    h[keep] = g * (rr * w)[None, :]
    if k < kmax:
        delta = -(h @ r)
        missed = _inconsistent(jac, delta, r, tol)
        if missed.size:
            if nk <= m:
                v = np.abs(vt[-1])
                involved = [variable_names[keep[j]] for j in range(nk) if v[j] > 0.1 * v.max()]
                why = (f"the variables {_quote(involved)} cannot be moved independently: one "
                       f"combination of them does not change the goals")
            else:
                wv = np.abs(u[:, -1])
                involved = [goal_names[i] for i in range(m) if wv[i] > 0.1 * wv.max()]
                why = f"the goals {_quote(involved)} are not independent: the variables cannot meet them separately"
            raise SingularJacobian(f"{why} (equilibrated singular values below RankTolerance = {tau:g} "
                                   f"of the largest count as zero; sigma_min/sigma_max = {cond['ratio']:.3g})",
                                   cond)
    return StepOperator(n=n, m=m, conditioning=cond, _h=h, _jac=jac)


# --------------------------------------------------------------------------------------------
# sparse route
# --------------------------------------------------------------------------------------------
def _sigma_max(a) -> float:
    """sigma_max of sparse ``a``: ARPACK (``svds``, tol 1e-8), else power iteration."""
    if min(a.shape) > 1:
        try:
            v0 = np.random.default_rng(12345).standard_normal(min(a.shape))
            return float(spla.svds(a, k=1, tol=1e-8, v0=v0, return_singular_vectors=False)[0])
        except (spla.ArpackNoConvergence, spla.ArpackError, ValueError):
            pass
    return _power_sigma_max(a)


def _power_sigma_max(a, iters: int = 100) -> float:
    """sigma_max by power iteration on ``A^T A`` (Rayleigh quotient ``|A x|``: a lower bound)."""
    x = np.random.default_rng(12345).standard_normal(a.shape[1])
    x /= np.linalg.norm(x)
    est = 0.0
    for _ in range(iters):
        ax = a @ x
        new = float(np.linalg.norm(ax))
        y = a.T @ ax
        ny = float(np.linalg.norm(y))
        if ny == 0.0:
            return new
        x = y / ny
        if abs(new - est) <= 1e-8 * new:
            break
        est = new
    return max(new, est)


def _inverse_sigma_min(inv_gram, size: int, iters: int = 30) -> float:
    """sigma_min from inverse iteration with ``inv_gram(x) = (A^T A)^-1 x`` (or ``(A A^T)^-1``).

    The estimate is an upper bound of the true sigma_min that converges to it.
    """
    x = np.random.default_rng(54321).standard_normal(size)
    x /= np.linalg.norm(x)
    est = math.inf
    for _ in range(iters):
        y = inv_gram(x)
        ny = float(np.linalg.norm(y))
        if not math.isfinite(ny) or ny == 0.0:
            return 0.0
        new = 1.0 / math.sqrt(ny)
        x = y / ny
        if abs(new - est) <= 1e-4 * new:
            return new
        est = new
    return est


def _refined(lu, kmat, rhs, steps: int = 2) -> np.ndarray:
    z = lu.solve(rhs)
    for _ in range(steps):
        z = z + lu.solve(rhs - kmat @ z)
    return z


def _sparse(jac, tol, r, variable_names, goal_names, tau) -> StepOperator:
    m, n = jac.shape
    w = 1.0 / tol
    b = sp.csr_matrix(sp.diags(w) @ jac)
    keep, row, col = _structural(b, (variable_names, goal_names), tau)
    _check_parallel(b, keep, row, col, variable_names, goal_names, tau)
    bk = sp.csc_matrix(b[:, keep]) if len(keep) < n else sp.csc_matrix(b)
    nk = len(keep)
    if m < nk:  # minimum norm in scaled variables: rows equilibrated, columns not
        d = np.ones(nk)
        rr = 1.0 / _norms(bk, 1)
    else:
        rr = 1.0 / _norms(bk, 1) if m == nk else np.ones(m)
        d = 1.0 / _norms(sp.diags(rr) @ bk, 0)
    a = sp.csc_matrix(sp.diags(rr) @ bk @ sp.diags(d))
    smax = _sigma_max(a)
    cond: dict = {"sigma_max": smax, "rank_tolerance": tau, "shape": [m, n], "estimated": True,
                  "fallback": None}
    solve_y = None
    try:
        if m == nk:
            lu = spla.splu(a)
            cond["method"] = "sparse-lu"
            solve_y = (lambda rhs: _refined(lu, a, rhs))
            smin = _inverse_sigma_min(lambda x: lu.solve(lu.solve(x, trans="T")), nk)
        else:
            alpha = math.sqrt(tau) * smax
            cond["method"], cond["alpha"] = "sparse-augmented", alpha
            if m < nk:
                kmat = sp.bmat([[alpha * sp.identity(nk), a.T], [a, None]], format="csc")
                lu = spla.splu(kmat)

                def solve_y(rhs, lu=lu, kmat=kmat):
                    return _refined(lu, kmat, np.concatenate((np.zeros(nk), rhs)))[:nk]

                def inv_gram(x, lu=lu, kmat=kmat):  # (A A^T)^-1 x = -y / alpha
                    return -_refined(lu, kmat, np.concatenate((np.zeros(nk), x)), 0)[nk:] / alpha
                smin = _inverse_sigma_min(inv_gram, m)
            else:
                kmat = sp.bmat([[alpha * sp.identity(m), a], [a.T, None]], format="csc")
                lu = spla.splu(kmat)

                def solve_y(rhs, lu=lu, kmat=kmat):
                    return _refined(lu, kmat, np.concatenate((rhs, np.zeros(nk))))[m:]

                def inv_gram(x, lu=lu, kmat=kmat):  # (A^T A)^-1 x = -x_part / alpha
                    return -_refined(lu, kmat, np.concatenate((np.zeros(m), x)), 0)[m:] / alpha
                smin = _inverse_sigma_min(inv_gram, nk)
        cond.update(sigma_min=smin, ratio=smin / smax if smax > 0 else 0.0)
        if not cond["ratio"] > tau:
            cond["fallback"] = (f"estimated sigma_min/sigma_max = {cond['ratio']:.3g} is below "
                                f"RankTolerance = {tau:g}")
            solve_y = None
        else:
            cond.update(rank=min(m, nk), truncated=0)
    except RuntimeError as exc:  # splu: "Factor is exactly singular"
        cond["fallback"] = f"sparse LU failed ({exc})"
        cond.setdefault("sigma_min", 0.0)
        cond.setdefault("ratio", 0.0)
    if solve_y is None:
        cond.update(method="sparse-lsmr", rank=None, truncated=None, lsmr_tol=LSMR_TOL)
        cond.pop("alpha", None)
        a_s = sp.csc_matrix(sp.diags(rr) @ bk)  # no column equilibration: minimum norm in scaled variables
        d = np.ones(nk)

        def solve_y(rhs):
            out = spla.lsmr(a_s, rhs, atol=LSMR_TOL, btol=LSMR_TOL, conlim=1.0 / tau,
                            maxiter=max(1000, 10 * (m + nk)))
            cond["lsmr_istop"], cond["lsmr_iterations"] = int(out[1]), int(out[2])
            return out[0]

    scale = rr * w

    def apply(res: np.ndarray) -> np.ndarray:  # H r, with delta = -H r
        y = solve_y(scale * res)
        out = np.zeros(n)
        out[keep] = d * y
        return out

    op = StepOperator(n=n, m=m, conditioning=cond, _apply=apply, _jac=jac)
    if cond["method"] == "sparse-lsmr":
        delta = -(op @ r)
        missed = _inconsistent(jac, delta, r, tol)
        if missed.size:
            raise SingularJacobian(
                f"the Jacobian is numerically rank deficient ({cond['fallback']}) and the goals "
                f"{_quote([goal_names[i] for i in missed[:10]])}{' ...' if missed.size > 10 else ''} "
                f"cannot be met along the remaining directions", cond)
    return op


def factorize(jac, tolerances, variable_names: Sequence[str], goal_names: Sequence[str], *,
              residual: np.ndarray | None = None, rank_tolerance: float = DEFAULT_RANK_TOLERANCE,
              dense_max_entries: float | None = None) -> StepOperator:
    """The Newton step operator of ``jac`` (m, n) in scaled variables: ``delta = -(op @ r)``.

    Parameters
    ----------
    jac : ndarray or scipy.sparse matrix (m, n)
        d residual / d scaled variables.
    tolerances : ndarray (m,)
        Goal tolerances (row weights ``1/tol``).
    variable_names, goal_names : sequence of str
        For the messages.
    residual : ndarray (m,), optional
        The residual the step is for; needed to decide whether a numerically rank-deficient
        Jacobian is refused (zeros when omitted).
    rank_tolerance : float
        Singular values below ``rank_tolerance * sigma_max`` of the equilibrated Jacobian are
        truncated (dense) or trigger the LSMR fallback (sparse).
    dense_max_entries : float, optional
        A sparse ``jac`` with more than this many entries (m * n) takes the sparse route
        (default :data:`DENSE_MAX_ENTRIES`, read at call time).

    Returns
    -------
    StepOperator
        ``conditioning`` keys: ``method`` (``dense-svd``, ``sparse-lu``, ``sparse-augmented``,
        ``sparse-lsmr``), ``sigma_max``, ``sigma_min``, ``ratio`` (of the equilibrated matrix;
        estimates on the sparse route), ``rank``, ``truncated`` (singular values dropped; None when
        unknown), ``rank_tolerance``, ``shape`` ``[m, n]``, ``estimated`` (bool); sparse route also
        ``fallback`` (None or why LSMR was used), ``alpha`` (augmented system), ``lsmr_*``.

    Raises
    ------
    SingularJacobian
        The step cannot be taken; the message names the variables or goals concerned.
    """
    tol = np.asarray(tolerances, dtype=float)
    m, n = jac.shape
    r = np.zeros(m) if residual is None else np.asarray(residual, dtype=float)
    tau = check_rank_tolerance(rank_tolerance)
    limit = DENSE_MAX_ENTRIES if dense_max_entries is None else dense_max_entries
    if sp.issparse(jac) and m * n > limit:
        return _sparse(sp.csc_matrix(jac, dtype=float), tol, r, variable_names, goal_names, tau)
    dense = jac.toarray() if sp.issparse(jac) else np.asarray(jac, dtype=float)
    return _dense(dense, tol, r, variable_names, goal_names, tau)


def inverse_operator(jac: np.ndarray, variable_names: Sequence[str], goal_names: Sequence[str],
                     tolerances: np.ndarray | None = None, *,
                     rank_tolerance: float = DEFAULT_RANK_TOLERANCE) -> np.ndarray:
    """The dense matrix ``H`` (n, m) with ``step = -H @ residual`` (the dense route of
    :func:`factorize`; unit tolerances when omitted).

    Raises
    ------
    SingularJacobian
        ``jac`` is structurally singular, or numerically rank deficient and inconsistent.
    """
    jac = np.asarray(jac.toarray() if sp.issparse(jac) else jac, dtype=float)
    tol = np.ones(jac.shape[0]) if tolerances is None else tolerances
    return factorize(jac, tol, variable_names, goal_names, rank_tolerance=rank_tolerance,
                     dense_max_entries=math.inf).matrix()
