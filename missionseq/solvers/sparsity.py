"""Jacobians as the user's derivative callables return them: dense, ``scipy.sparse``, or the values
at a declared sparsity structure ``jacobian_structure = (rows, cols)``.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import scipy.sparse as sp

from missionseq.solvers.errors import SolverError

Structure = "tuple[np.ndarray, np.ndarray]"


def check_structure(structure, m: int, n: int) -> "tuple[np.ndarray, np.ndarray] | None":
    """Validate ``jacobian_structure = (rows, cols)`` of an (m, n) Jacobian; None passes through.

    Raises
    ------
    SolverError
        Not two integer arrays of equal length, an index out of range, or a position listed twice.
    """
    if structure is None:
        return None
    try:
        rows, cols = structure
    except (TypeError, ValueError):
        raise SolverError("jacobian_structure must be a pair (rows, cols) of integer arrays") from None
    rows, cols = np.asarray(rows), np.asarray(cols)
    for label, idx, size in (("rows", rows, m), ("cols", cols, n)):
        if idx.ndim != 1 or (idx.size and not np.issubdtype(idx.dtype, np.integer)):
            raise SolverError(f"jacobian_structure {label} must be a 1-D array of integers "
                              f"(got dtype {idx.dtype}, shape {idx.shape})")
        if idx.size and (idx.min() < 0 or idx.max() >= size):
            raise SolverError(f"jacobian_structure {label} must lie in [0, {size - 1}] "
                              f"(got {idx.min()} .. {idx.max()})")
    if rows.shape != cols.shape:
        raise SolverError(f"jacobian_structure has {rows.size} rows but {cols.size} cols")
    rows, cols = rows.astype(np.int64), cols.astype(np.int64)
    lin = rows * n + cols
    if np.unique(lin).size != lin.size:
        raise SolverError("jacobian_structure lists a position twice")
    return rows, cols


def as_jacobian(raw, m: int, n: int, structure, what: str = "the jacobian function",
                names: "tuple[Sequence[str], Sequence[str]] | None" = None):
    """The user's Jacobian ``raw`` as an (m, n) ndarray, or a CSC matrix when it is sparse or a
    structure was declared.

    ``raw`` may be a dense (m, n) array, any ``scipy.sparse`` matrix or array, or (with a
    ``structure``) a 1-D array of its ``nnz`` values in the structure's order. With a structure, a
    non-zero outside it is an error (the structure is what IPOPT is told and what stays fixed).

    Raises
    ------
    SolverError
        Wrong shape, or a non-zero outside the declared structure (named by goal and variable when
        ``names = (goal_names, variable_names)`` is given).
    """
    if sp.issparse(raw):
        if raw.shape != (m, n):
            raise SolverError(f"{what} returned a sparse matrix of shape {raw.shape}; expected ({m}, {n})")
        jac = sp.csc_matrix(raw, dtype=float)
        if structure is not None:
            coo = jac.tocoo()
            nz = coo.data != 0.0
            _outside(coo.row[nz], coo.col[nz], structure, m, n, what, names)
        return jac
    arr = np.asarray(raw, dtype=float)
    if structure is not None:
        rows, cols = structure
        if arr.ndim == 1 and arr.shape == rows.shape and not (arr.shape == (n,) and m == 1):
            return sp.csc_matrix((arr, (rows, cols)), shape=(m, n))
        arr = np.atleast_2d(arr) if m == 1 and arr.ndim < 2 else arr
        if arr.shape != (m, n):
            raise SolverError(f"{what} returned shape {arr.shape}; expected ({m}, {n}) or the "
                              f"{rows.size} values of jacobian_structure")
        mask = np.ones((m, n), dtype=bool)
        mask[rows, cols] = False
        bad_r, bad_c = np.nonzero(mask & (arr != 0.0))
        _outside(bad_r, bad_c, None, m, n, what, names)
        return sp.csc_matrix((arr[rows, cols], (rows, cols)), shape=(m, n))
    arr = np.atleast_2d(arr) if m == 1 and arr.ndim < 2 else arr
    if arr.shape != (m, n):
        raise SolverError(f"{what} returned shape {arr.shape}; expected ({m}, {n})")
    return arr


def _outside(r, c, structure, m, n, what, names) -> None:
    """Raise if any (r, c) is not in ``structure`` (all of them are outside when it is None)."""
    r, c = np.asarray(r, dtype=np.int64), np.asarray(c, dtype=np.int64)
    if structure is not None and r.size:
        rows, cols = structure
        inside = np.isin(r * n + c, rows * n + cols)
        r, c = r[~inside], c[~inside]
    if r.size:
        i, j = int(r[0]), int(c[0])
        where = (f"goal '{names[0][i]}', variable '{names[1][j]}'" if names else f"({i}, {j})")
        raise SolverError(f"{what} returned a non-zero at {where}, outside jacobian_structure "
                          f"({r.size} such entries)")
