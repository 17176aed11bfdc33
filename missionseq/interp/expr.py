"""Compile checked expressions and conditions into closures ``f(world) -> value``.

Each AST expression is compiled once (cached by node), so solver loops evaluate closures, not
trees. Values are floats, numpy arrays (Arrays and matrix math, MATLAB-style), or strings.
Nothing in a script can run Python: only the operators and functions listed here exist.
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from missionseq.interp import params
from missionseq.lang import ast as A
from missionseq.lang.checker import CheckedScript, canonical_function
from missionseq.lang.diagnostics import RunError

Value = object
Compiled = Callable[[object], Value]



def _mod(a, b):
    return np.mod(a, b)


FUNCTIONS: dict[str, Callable] = {
    "sin": np.sin, "cos": np.cos, "tan": np.tan, "asin": np.arcsin, "acos": np.arccos, "atan": np.arctan,
    "atan2": np.arctan2, "sqrt": np.sqrt, "abs": np.abs, "exp": np.exp, "log": np.log, "log10": np.log10,
    "mod": _mod, "floor": np.floor, "ceil": np.ceil, "DegToRad": np.deg2rad, "RadToDeg": np.rad2deg,
    "sinh": np.sinh, "cosh": np.cosh, "tanh": np.tanh, "fix": np.trunc, "max": np.maximum, "min": np.minimum,
    "norm": lambda a: float(np.linalg.norm(np.asarray(a, dtype=float))),
    "cross": lambda a, b: np.cross(np.ravel(a), np.ravel(b)).reshape(np.shape(a)),
    "dot": lambda a, b: float(np.dot(np.ravel(a), np.ravel(b))),
    "transpose": lambda a: np.transpose(np.atleast_2d(a)),
    "inv": lambda a: np.linalg.inv(np.atleast_2d(a)),
    "det": lambda a: float(np.linalg.det(np.atleast_2d(a))),
    "zeros": lambda m, n: np.zeros((int(m), int(n))),
    "ones": lambda m, n: np.ones((int(m), int(n))),
    "eye": lambda n: np.eye(int(n)),
    "diag": lambda a: _diag(a),
    "sprintf": lambda fmt, *args: _sprintf(fmt, args),
    "strcat": lambda *args: "".join(_text(a, "strcat") for a in args),
    "strcmp": lambda a, b: 1.0 if _text(a, "strcmp") == _text(b, "strcmp") else 0.0,
    "strfind": lambda a, b: float(_text(a, "strfind").find(_text(b, "strfind")) + 1 or -1),
}


#: Functions that raise no floating-point warning for a finite float argument.
_FINITE_SAFE = (np.sin, np.cos, np.tan, np.arctan, np.abs, np.floor, np.ceil, np.trunc, np.tanh)
#: Below this magnitude a sum, difference or product of two floats cannot overflow (nor a
#: quotient by a divisor above its inverse).
_SAFE_MAG = 1e150


def _quiet_arith(a, b) -> bool:
    """True when ``a op b`` (+, -, *, ^) of these operands cannot raise a numpy floating-point
    warning: Python floats (numpy is not involved), or float64 scalars of moderate magnitude."""
    ta, tb = type(a), type(b)
    if ta is float and tb is float:
        return True
    return ((ta is float or ta is np.float64) and (tb is float or tb is np.float64)
            and abs(a) < _SAFE_MAG and abs(b) < _SAFE_MAG)


def _quiet_divide(a, b) -> bool:
    """:func:`_quiet_arith` for ``a / b``: also a divisor away from zero."""
    ta, tb = type(a), type(b)
    if ta is float and tb is float:
        return True
    return ((ta is float or ta is np.float64) and (tb is float or tb is np.float64)
            and abs(a) < _SAFE_MAG and 1.0 / _SAFE_MAG < abs(b) < _SAFE_MAG)


def _diag(a):
    """MATLAB's diag: a vector -> the square matrix with it on the diagonal; a matrix -> its
    diagonal as a column."""
    arr = np.atleast_2d(np.asarray(a, dtype=float))
    if 1 in arr.shape:
        return np.diag(arr.ravel())
    return np.diag(arr).reshape(-1, 1)


def _text(v, fn: str) -> str:
    if not isinstance(v, str):
        raise TypeError(f"{fn} takes text, not a number")
    return v


def _sprintf(fmt, args) -> str:
    """GMAT's sprintf: C format specs (``%10.7f``, ``%e``, ``%g``, ``%s``), one argument each (GMAT
    counts the ``%`` and ``*`` signs of the format against the arguments)."""
    fmt = _text(fmt, "sprintf")
    if fmt.count("%") + fmt.count("*") != len(args):
        raise TypeError("the number of format specs and arguments does not match")
    vals = tuple(a if isinstance(a, str) else float(np.asarray(a, dtype=float).reshape(())) for a in args)
    return fmt % vals


def _unwrap(v):
    """1x1 arrays act as scalars."""
    if isinstance(v, np.ndarray) and v.size == 1:
        return float(v.reshape(()))
    return v


def _matmul(a, b):
    if np.ndim(a) == 0 or np.ndim(b) == 0:
        return a * b
    return _unwrap(np.atleast_2d(a) @ np.atleast_2d(b))


def _power(a, b):
    if np.ndim(a) == 0:
        return float(a) ** float(b) if not (a < 0 and float(b) != int(b)) else float("nan")
    return np.linalg.matrix_power(np.atleast_2d(a), int(b))


BINARY = {
    "+": lambda a, b: a + b, "-": lambda a, b: a - b, "*": _matmul,
    "/": lambda a, b: a / b if np.ndim(b) == 0 else _unwrap(np.atleast_2d(a) @ np.linalg.inv(np.atleast_2d(b))),
    "^": _power,
}
COMPARE = {"<": np.less, "<=": np.less_equal, ">": np.greater, ">=": np.greater_equal, "==": np.equal,
           "~=": np.not_equal}


class Compiler:
    """Compiles expressions of one checked script for one run (``frames`` reads orbit parameters)."""

    def __init__(self, checked: CheckedScript, frames) -> None:
        self.checked = checked
        self.frames = frames
        self._cache: dict[object, Compiled] = {}
        from missionseq.interp.gmat_random import GmatRandom

        #: rand()/randn() draw from GMAT's generator; SetSeed(n) re-seeds it
        self.random = GmatRandom()

    def expr(self, e: A.Expr) -> Compiled:
        f = self._cache.get(e)
        if f is None:
            f = self._compile(e)
            self._cache[e] = f
        return f

    def value(self, e: A.Expr, world) -> Value:
        return self.expr(e)(world)

    def _compile(self, e: A.Expr) -> Compiled:  # noqa: C901 - one dispatch
        match e:
            case A.Number():
                v = e.value
                return lambda w: v
            case A.Bool():
                v = 1.0 if e.value else 0.0
                return lambda w: v
            case A.String():
                s = e.value
                return lambda w: s
            case A.Name():
                if e not in self.checked.refs and e.dotted == "pi":
                    return lambda w: math.pi
                ref = self.checked.refs[e]
                frames = self.frames
                return lambda w: params.read(ref, w, frames)
            case A.Call():
                return self._call(e)
            case A.Matrix():
                cells = [[self.expr(x) for x in row] for row in e.rows]
                def mat(w):
                    rows = [np.hstack([np.ravel(np.asarray(c(w), dtype=float)) for c in row]) for row in cells]
                    return np.vstack(rows) if len(rows) > 1 else rows[0][None, :]
                return mat
            case A.ListLit():
                items = [self.expr(x) for x in e.items]
                return lambda w: [f(w) for f in items]
            case A.Unary():
                f = self.expr(e.operand)
                return (lambda w: -f(w)) if e.op == "-" else f
            case A.Transpose():
                f = self.expr(e.operand)
                return lambda w: np.transpose(np.atleast_2d(f(w))) if np.ndim(f(w)) else f(w)
            case A.Binary():
                fa, fb, op = self.expr(e.left), self.expr(e.right), BINARY[e.op]
                span = e.span

                quiet = _quiet_divide if e.op == "/" else _quiet_arith

                def binop(w):
                    try:
                        a, b = fa(w), fb(w)
                        if quiet(a, b):  # no floating-point warning to silence: skip numpy's errstate
                            return op(a, b)
                        with np.errstate(all="ignore"):
                            return op(a, b)
                    except (ValueError, TypeError, np.linalg.LinAlgError) as exc:
                        raise RunError("R105", f"cannot compute '{e.op}': {exc}", span) from exc
                return binop
            case A.Compare() | A.Logical():
                return self.cond(e)
        raise RunError("R106", f"cannot evaluate {type(e).__name__}", getattr(e, "span", None))

    def _call(self, e: A.Call) -> Compiled:
        args = [self.expr(a) for a in e.args]
        if self.checked.calls.get(e) == "array":
            ref = self.checked.refs[e.func]
            span = e.span

            def element(w):
                arr = w.arrays[ref.owner]
                idx = [int(round(float(a(w)))) - 1 for a in args]
                if len(idx) == 1:
                    flat = arr.reshape(-1, order="F")
                    if not 0 <= idx[0] < flat.size:
                        raise RunError("R107", f"index {idx[0] + 1} is outside Array {ref.owner} ({flat.size} elements)", span)
                    return float(flat[idx[0]])
                if not (0 <= idx[0] < arr.shape[0] and 0 <= idx[1] < arr.shape[1]):
                    raise RunError("R107", f"index ({idx[0] + 1},{idx[1] + 1}) is outside Array {ref.owner} "
                                           f"{arr.shape[0]}x{arr.shape[1]}", span)
                return float(arr[idx[0], idx[1]])
            return element
        name = canonical_function(e.func.dotted)
        fn = {"rand": self.random.uniform, "randn": self.random.gaussian}.get(name) or FUNCTIONS[name]
        span = e.span
        if len(args) == 1 and (fn in _FINITE_SAFE or fn is np.sqrt):
            a0, nonneg = args[0], fn is np.sqrt

            def call1(w):
                x = a0(w)
                # a finite Python float (>= 0 for sqrt): the ufunc raises no floating-point warning,
                # so numpy's errstate is not needed; the value is the same
                if type(x) is float and math.isfinite(x) and (x >= 0.0 or not nonneg):
                    return fn(x)
                try:
                    with np.errstate(all="ignore"):
                        return _unwrap(fn(x))
                except (ValueError, TypeError, np.linalg.LinAlgError) as exc:
                    raise RunError("R105", f"{name}: {exc}", span) from exc
            return call1

        def call(w):
            try:
                with np.errstate(all="ignore"):
                    return _unwrap(fn(*[a(w) for a in args]))
            except (ValueError, TypeError, np.linalg.LinAlgError) as exc:
                raise RunError("R105", f"{name}: {exc}", span) from exc
        return call

    def cond(self, c) -> Compiled:
        if isinstance(c, A.Logical):
            fa, fb = self.cond(c.left), self.cond(c.right)
            if c.op == "&":
                return lambda w: bool(fa(w)) and bool(fb(w))
            return lambda w: bool(fa(w)) or bool(fb(w))
        if isinstance(c, A.Compare):
            fa, fb, op = self.expr(c.left), self.expr(c.right), COMPARE[c.op]
            return lambda w: bool(np.all(op(fa(w), fb(w))))
        f = self.expr(c)
        return lambda w: bool(np.all(np.asarray(f(w)) != 0))

    def assign_target(self, target, value, world) -> None:
        """Store ``value`` in an assignment target (a parameter Name or an Array element Call)."""
        if isinstance(target, A.Call):
            ref = self.checked.refs[target.func]
            arr = world.arrays[ref.owner]
            idx = [int(round(float(self.value(a, world)))) - 1 for a in target.args]
            try:
                if len(idx) == 1:
                    r, c = np.unravel_index(idx[0], arr.shape, order="F")
                    arr[r, c] = float(value)
                else:
                    if idx[0] < 0 or idx[1] < 0:
                        raise IndexError("index must be >= 1")
                    arr[idx[0], idx[1]] = float(value)
            except (IndexError, ValueError) as exc:
                raise RunError("R107", f"cannot set {ref.owner}({', '.join(str(i + 1) for i in idx)}): {exc}",
                               target.span) from exc
            return
        params.write(self.checked.refs[target], value, world, self.frames)
