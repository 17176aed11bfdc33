"""Frozen AST of a mission script.

The parser (:mod:`missionseq.lang.parser`) turns Lark's parse tree into these nodes in a separate
pass; every node carries a :class:`~missionseq.lang.span.Span`. Nothing here imports numerics.

Two sections, as in GMAT: the *resource* section (``Create`` and literal field assignments) and the
*mission* section after ``BeginMissionSequence`` (commands and assignments with full expressions).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Union

from missionseq.lang.span import Span

# --------------------------------------------------------------------------------------------
# Expressions
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Number:
    """A numeric literal (always a float; ``text`` keeps the source spelling)."""

    value: float
    text: str
    span: Span


@dataclass(frozen=True, slots=True)
class String:
    """A single-quoted string literal (GMAT strings have no escapes)."""

    value: str
    span: Span


@dataclass(frozen=True, slots=True)
class Bool:
    """``true``/``false``/``On``/``Off`` in any case."""

    value: bool
    text: str
    span: Span


@dataclass(frozen=True, slots=True)
class Name:
    """A possibly dotted name: ``Sat``, ``Sat.X``, ``Sat.EarthMJ2000Eq.VX``, ``FM.GravityField.Earth.Degree``.

    ``part_spans`` has one span per part, so a diagnostic can underline the part that is wrong.
    """

    parts: tuple[str, ...]
    part_spans: tuple[Span, ...]
    span: Span

    @property
    def dotted(self) -> str:
        return ".".join(self.parts)


@dataclass(frozen=True, slots=True)
class Call:
    """``f(a, b)``: a function call *or* an array element ``A(1, 2)``; the checker decides which.

    ``func`` is a :class:`Name` (``Sat.Thruster1.ThrustDirection1`` is never called, but
    ``A(1,1)`` and ``sin(x)`` both are).
    """

    func: Name
    args: tuple["Expr", ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Matrix:
    """A bracketed numeric array: ``[1 2 3]`` (one row), ``[1, 2; 3, 4]`` (rows split by ``;``).

    In the mission section the elements may be expressions.
    """

    rows: tuple[tuple["Expr", ...], ...]
    span: Span


@dataclass(frozen=True, slots=True)
class ListLit:
    """A brace list: ``{Earth, Luna}`` or ``{'a', 'b'}``."""

    items: tuple["Expr", ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Unary:
    """``-x`` or ``+x``."""

    op: str
    operand: "Expr"
    span: Span


@dataclass(frozen=True, slots=True)
class Binary:
    """Arithmetic ``+ - * / ^``."""

    op: str
    left: "Expr"
    right: "Expr"
    span: Span


@dataclass(frozen=True, slots=True)
class Transpose:
    """Postfix ``'``."""

    operand: "Expr"
    span: Span


@dataclass(frozen=True, slots=True)
class Compare:
    """``< <= > >= == ~=`` between two expressions (conditions only)."""

    op: str
    left: "Expr"
    right: "Expr"
    span: Span


@dataclass(frozen=True, slots=True)
class Logical:
    """``&`` / ``|`` between conditions (``&`` binds tighter, as in GMAT)."""

    op: str
    left: "Cond"
    right: "Cond"
    span: Span


Expr = Union[Number, String, Bool, Name, Call, Matrix, ListLit, Unary, Binary, Transpose]
Cond = Union[Compare, Logical]

# --------------------------------------------------------------------------------------------
# Resource section
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class CreatedName:
    """One name in a ``Create``; ``dims`` for ``Create Array A[3, 1]`` (else empty)."""

    name: str
    dims: tuple[int, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Create:
    """``Create Spacecraft Sat Sat2``."""

    type_name: str
    type_span: Span
    names: tuple[CreatedName, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class FieldAssign:
    """A resource-section assignment ``Sat.SMA = 7000`` (value is a literal, list, matrix or name).

    ``value`` may be a :class:`Unary` minus on a number; anything else non-literal is reported by
    the checker.
    """

    target: Name
    value: Expr
    span: Span
    #: ``A(1, 2) = 5`` in the resource section: the element's indices (1-based), else empty
    indices: tuple["Expr", ...] = ()


# --------------------------------------------------------------------------------------------
# Mission section
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Option:
    """``Name = value`` inside a ``{...}`` option list (``{Tolerance = 0.1}``, ``{SolveMode = Solve}``)."""

    name: str
    value: Expr
    span: Span


@dataclass(frozen=True, slots=True)
class Assign:
    """Mission-section assignment; ``target`` is a :class:`Name` or a :class:`Call` (``A(1,2) = 3``)."""

    target: Union[Name, Call]
    value: Expr
    span: Span


@dataclass(frozen=True, slots=True)
class StopCondition:
    """``Sat.ElapsedSecs = 100`` or ``Sat.Periapsis`` (``value`` is None) inside Propagate braces."""

    param: Name
    value: Expr | None
    span: Span


@dataclass(frozen=True, slots=True)
class PropGroup:
    """``Prop(Sat1, Sat2)``: a propagator and the spacecraft it moves."""

    propagator: str
    propagator_span: Span
    spacecraft: tuple[Name, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Propagate:
    """``Propagate ['label'] [BackProp|Synchronized] Prop(Sat) ... {stops}``.

    ``backprop`` applies to every group (GMAT puts the keyword before the first group).
    ``options`` holds non-stop entries in the braces (``StopTolerance = 1e-7``).
    """

    label: str | None
    mode: str | None
    backprop: bool
    groups: tuple[PropGroup, ...]
    stops: tuple[StopCondition, ...]
    options: tuple[Option, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Maneuver:
    """``Maneuver ['label'] Burn(Sat)``."""

    label: str | None
    burn: str
    burn_span: Span
    spacecraft: Name
    span: Span


@dataclass(frozen=True, slots=True)
class FiniteBurnToggle:
    """``BeginFiniteBurn Burn(Sat)`` (``begin`` True) or ``EndFiniteBurn Burn(Sat)``."""

    label: str | None
    begin: bool
    burn: str
    burn_span: Span
    spacecraft: tuple[Name, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Vary:
    """``Vary ['label'] Solver(target = initial, {Perturbation = ..., Lower = ..., ...})``.

    ``initial`` is None for ``Vary DC(Burn.Element1)`` (start from the current value).
    """

    label: str | None
    solver: str
    solver_span: Span
    target: Union[Name, Call]
    initial: Expr | None
    options: tuple[Option, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Achieve:
    """``Achieve ['label'] Solver(Sat.RMAG = 42164, {Tolerance = 0.1})``."""

    label: str | None
    solver: str
    solver_span: Span
    goal: Expr
    value: Expr
    options: tuple[Option, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Minimize:
    """``Minimize ['label'] Solver(objective)``."""

    label: str | None
    solver: str
    solver_span: Span
    objective: Expr
    span: Span


@dataclass(frozen=True, slots=True)
class NonlinearConstraint:
    """``NonlinearConstraint ['label'] Solver(lhs <= rhs)`` with ``op`` one of ``= <= >=``."""

    label: str | None
    solver: str
    solver_span: Span
    lhs: Expr
    op: str
    rhs: Expr
    options: tuple[Option, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Report:
    """``Report ['label'] ReportFileName item item ...``."""

    label: str | None
    file: str
    file_span: Span
    items: tuple[Expr, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Toggle:
    """``Toggle ['label'] Sub1 Sub2 On|Off``."""

    label: str | None
    targets: tuple[Name, ...]
    on: bool
    span: Span


@dataclass(frozen=True, slots=True)
class Stop:
    """``Stop``: end the mission here (success)."""

    label: str | None
    span: Span


@dataclass(frozen=True, slots=True)
class RunCovarianceAnalysis:
    """``RunCovarianceAnalysis ['label'] Estimator`` (extension): the formal orbit-determination
    covariance of a ``BatchEstimator``'s simulated tracking, stored in the spacecraft's
    ``OrbitErrorCovariance``."""

    label: str | None
    estimator: str
    estimator_span: Span
    span: Span


@dataclass(frozen=True, slots=True)
class OtherCommand:
    """A command the language accepts but the engine does not model (``PenUp``, ``MarkPoint``,
    ``ClearPlot``, ...): the checker warns (plot-only) or errors (cannot execute)."""

    keyword: str
    label: str | None
    text: str
    span: Span


@dataclass(frozen=True, slots=True)
class IfBlock:
    """``If cond ... [Else ...] EndIf``."""

    label: str | None
    condition: Cond
    body: tuple["Stmt", ...]
    orelse: tuple["Stmt", ...]
    span: Span


@dataclass(frozen=True, slots=True)
class WhileBlock:
    label: str | None
    condition: Cond
    body: tuple["Stmt", ...]
    span: Span


@dataclass(frozen=True, slots=True)
class ForBlock:
    """``For I = start:end`` or ``For I = start:step:end`` (inclusive end, as in GMAT)."""

    label: str | None
    var: Name
    start: Expr
    step: Expr | None
    end: Expr
    body: tuple["Stmt", ...]
    span: Span


@dataclass(frozen=True, slots=True)
class SolverBlock:
    """``Target ['label'] DC {SolveMode = Solve, ExitMode = ...} ... EndTarget`` (kind "Target")
    or the same for ``Optimize`` (kind "Optimize")."""

    kind: str
    label: str | None
    solver: str
    solver_span: Span
    options: tuple[Option, ...]
    body: tuple["Stmt", ...]
    span: Span


@dataclass(frozen=True, slots=True)
class ScriptBlock:
    """``BeginScript ... EndScript``: a grouping of commands (GMAT's GUI grouping)."""

    label: str | None
    body: tuple["Stmt", ...]
    span: Span


@dataclass(frozen=True, slots=True)
class AnalyzeBlock:
    """Extension: ``Analyze ['label'] Method1 Method2 (Sat) {Outputs = {...}, ...} ... EndAnalyze``.

    Runs ``body`` once per sample drawn from the spacecraft's covariance, for each covariance
    method resource named (``UnscentedTransform``, ``LinearCovariance``, ``MonteCarlo``).
    """

    label: str | None
    methods: tuple[Name, ...]
    spacecraft: Name
    options: tuple[Option, ...]
    body: tuple["Stmt", ...]
    span: Span


Stmt = Union[
    Assign,
    Propagate,
    Maneuver,
    FiniteBurnToggle,
    Vary,
    Achieve,
    Minimize,
    NonlinearConstraint,
    Report,
    Toggle,
    Stop,
    RunCovarianceAnalysis,
    OtherCommand,
    IfBlock,
    WhileBlock,
    ForBlock,
    SolverBlock,
    ScriptBlock,
    AnalyzeBlock,
]

ResourceStmt = Union[Create, FieldAssign]


@dataclass(frozen=True, slots=True)
class Script:
    """A whole parsed script: resource statements, then the mission sequence.

    ``files`` lists every file read (the main one first, then includes), for diagnostics.
    ``has_mission_sequence`` is False when ``BeginMissionSequence`` is absent (GMAT allows it).
    """

    path: str
    resources: tuple[ResourceStmt, ...]
    mission: tuple[Stmt, ...]
    has_mission_sequence: bool
    span: Span
    files: tuple[str, ...] = field(default=())
