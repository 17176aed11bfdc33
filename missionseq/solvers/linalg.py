"""The corrector's linear algebra: invert (or pseudo-invert) a Jacobian, or say why it cannot.

GMAT (``DifferentialCorrector::InvertJacobian``) inverts square Jacobians and uses the
normal-equations pseudo-inverse for non-square ones; it throws when the inversion fails. Here a
rank-deficient Jacobian is detected on the row- and column-equilibrated matrix (so variable and
goal units do not matter) and described by the variables or goals concerned.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

#: A column (or row) whose norm is below this fraction of the largest is treated as zero.
ZERO_RTOL = 1e-12
#: Singular values below this fraction of the largest (after equilibration) count as zero.
RANK_RTOL = 1e-10


class SingularJacobian(Exception):
    """Internal signal: the Jacobian cannot be inverted; ``str(self)`` says why."""


def _quote(names: Sequence[str]) -> str:
    return ", ".join(f"'{n}'" for n in names)


def rank_problem(jac: np.ndarray, variable_names: Sequence[str], goal_names: Sequence[str]) -> str | None:
    """Describe why ``jac`` (m, n) is rank deficient, or return None if it has full rank."""
    jac = np.asarray(jac, dtype=float)
    if not np.all(np.isfinite(jac)):
        return "the Jacobian contains non-finite values"
    m, n = jac.shape
    scale = np.max(np.abs(jac)) if jac.size else 0.0
    if scale == 0.0:
        return f"the goals do not depend on any of the variables {_quote(variable_names)}"
    col = np.linalg.norm(jac, axis=0)
    row = np.linalg.norm(jac, axis=1)
    dead_cols = [variable_names[j] for j in range(n) if col[j] <= ZERO_RTOL * col.max()]
    if dead_cols and n <= m:
        return f"the goals do not depend on the variable(s) {_quote(dead_cols)}"
    dead_rows = [goal_names[i] for i in range(m) if row[i] <= ZERO_RTOL * row.max()]
    if dead_rows:
        return f"the goal(s) {_quote(dead_rows)} do not depend on any variable"
    if dead_cols:  # more variables than goals: a free variable is not fatal by itself
        keep = [j for j in range(n) if col[j] > ZERO_RTOL * col.max()]
        jac = jac[:, keep]
        variable_names = [variable_names[j] for j in keep]
        col = col[keep]
        n = len(keep)
    eq = jac / row[:, None] / col[None, :]
    u, sv, vt = np.linalg.svd(eq)
    rank = int(np.sum(sv > RANK_RTOL * sv[0]))
    if rank >= min(m, n):
        return None
    if n <= m:
        v = np.abs(vt[-1])
        involved = [variable_names[j] for j in range(n) if v[j] > 0.1 * v.max()]
        return (f"the variables {_quote(involved)} cannot be moved independently: one "
                f"combination of them does not change the goals")
    w = np.abs(u[:, -1])
    involved = [goal_names[i] for i in range(m) if w[i] > 0.1 * w.max()]
    return f"the goals {_quote(involved)} are not independent: the variables cannot meet them separately"


def inverse_operator(jac: np.ndarray, variable_names: Sequence[str], goal_names: Sequence[str]) -> np.ndarray:
    """The matrix ``H`` (n, m) with ``step = -H @ residual``.

    Square Jacobians are inverted; others get the Moore-Penrose pseudo-inverse (least squares
    for more goals than variables, minimum-norm step for more variables than goals).

    Raises
    ------
    SingularJacobian
        ``jac`` is rank deficient; the message names the variables or goals concerned.
    """
    why = rank_problem(jac, variable_names, goal_names)
    if why is not None:
        raise SingularJacobian(why)
    m, n = jac.shape
    if m == n:
        return np.linalg.inv(jac)
    return np.linalg.pinv(jac)
