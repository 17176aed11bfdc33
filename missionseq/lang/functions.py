"""GMAT functions (``Create GmatFunction F`` and a ``F.gmf`` file), expanded in place before checking.

A call in the mission sequence -- ``[out1, out2] = F(in1, in2)``, ``F(in1)`` or a bare ``F`` --
becomes a ``BeginScript`` block holding, in order: the copies of the inputs into the function's
parameters, the function's mission sequence, and the copies of its outputs into the caller's
targets. The function's own objects (its ``Create`` lines and its parameters) become objects of
the script named ``name@F<k>`` (``k`` numbers the call sites), so each call site has its own,
fresh as GMAT's function objects are at a call. Names the function does not create are the
caller's objects when GMAT would let the function see them: declared ``Global`` (in the script
or the function), or one of GMAT's automatic globals (built-in bodies and coordinate systems,
``CoordinateSystem``, ``Propagator``, ``Barycenter``, ``LibrationPoint`` resources).

Inputs are passed by value, as in GMAT: a Variable, a number or an expression-free name of a
Variable, Array or String. Passing another resource (a Spacecraft, a burn) is E114 -- make it
``Global`` instead. A function is looked up as ``FunctionPath`` (relative to the script), else
``F.gmf`` beside the script, else in the folders of ``MISSIONSEQ_GMAT_FUNCTION_PATH``
(``os.pathsep``-separated; GMAT's ``GMAT_FUNCTION_PATH``).

Diagnostics: E112 (function file missing or its header unreadable, wrong number of inputs or
outputs), E114 (an input the engine cannot pass, recursion deeper than 20), E102 (a name the
function can neither create nor see). Errors inside the function file point into it.
"""
from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path

from missionseq.lang import ast as A
from missionseq.lang.diagnostics import DiagnosticBag, ScriptError
from missionseq.lang.span import Span

FUNCTION_PATH_ENV = "MISSIONSEQ_GMAT_FUNCTION_PATH"
AUTOMATIC_GLOBAL_TYPES = ("CoordinateSystem", "Propagator", "Barycenter", "LibrationPoint")
_HEADER = re.compile(r"^\s*function\s*(?:\[([^\]]*)\]\s*=\s*|(\w+)\s*=\s*)?(\w+)\s*(?:\(([^)]*)\))?\s*;?\s*$")
_CALL = re.compile(r"^\s*(?:\[([^\]]*)\]\s*=\s*)?(\w+)\s*(?:\(([^)]*)\))?\s*;?\s*$")
_NAME = re.compile(r"^[A-Za-z_]\w*$")
_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")
#: AST string fields that name an object
_NAME_FIELDS = ("propagator", "burn", "solver", "file", "estimator")
MAX_DEPTH = 20


@dataclasses.dataclass
class _Function:
    name: str
    path: str
    inputs: list[str]
    outputs: list[str]
    script: A.Script


def _split(text: str | None) -> list[str]:
    return [p for p in re.split(r"[\s,]+", text or "") if p]


class _Expander:
    def __init__(self, script: A.Script) -> None:
        self.script = script
        self.bag = DiagnosticBag()
        self.types: dict[str, str] = {}
        self.dims: dict[str, tuple[int, ...]] = {}
        for st in script.resources:
            if isinstance(st, A.Create):
                for cn in st.names:
                    self.types[cn.name] = st.type_name
                    self.dims[cn.name] = cn.dims
        self.functions = {n for n, t in self.types.items() if t == "GmatFunction"}
        self.paths: dict[str, str] = {}
        for st in script.resources:
            if (isinstance(st, A.FieldAssign) and len(st.target.parts) == 2 and st.target.parts[0] in self.functions
                    and st.target.parts[1] == "FunctionPath"):
                v = st.value
                self.paths[st.target.parts[0]] = v.value if isinstance(v, A.String) else getattr(v, "dotted", "")
        self.globals: set[str] = set()
        self._collect_globals(script.mission, self.globals)
        self.new_resources: list = []
        self.count = 0
        self.loaded: dict[str, _Function | None] = {}

    @staticmethod
    def _collect_globals(stmts, out: set[str]) -> None:
        for s in stmts:
            if isinstance(s, A.OtherCommand) and s.keyword == "Global":
                out.update(n for n in _split(s.text) if n != "...")
            for body in ("body", "orelse"):
                _Expander._collect_globals(getattr(s, body, ()) or (), out)

    # ---------------------------------------------------------------- loading
    def _find(self, name: str) -> Path | None:
        base = Path(self.script.path).parent
        cands = []
        if name in self.paths:
            p = Path(self.paths[name])
            p = p if p.is_absolute() else base / p
            cands += [p, p / f"{name}.gmf"]
        cands.append(base / f"{name}.gmf")
        for folder in os.environ.get(FUNCTION_PATH_ENV, "").split(os.pathsep):
            if folder:
                cands.append(Path(folder) / f"{name}.gmf")
        return next((c for c in cands if c.is_file()), None)

    def _load(self, name: str, span: Span) -> _Function | None:
        if name in self.loaded:
            return self.loaded[name]
        from missionseq.lang.parser import parse_text

        self.loaded[name] = None
        path = self._find(name)
        if path is None:
            self.bag.error("E112", f"GMAT function '{name}': no file {name}.gmf beside the script, at its "
                                   f"FunctionPath or in ${FUNCTION_PATH_ENV}", span)
            return None
        try:
            lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
        except OSError as exc:
            self.bag.error("E112", f"GMAT function '{name}': cannot read {path}: {exc.strerror or exc}", span)
            return None
        header = None
        for i, ln in enumerate(lines):
            code = ln.split("%", 1)[0].strip()
            if not code:
                continue
            header = (i, _HEADER.match(code))
            break
        if header is None or header[1] is None or header[1].group(3) != name:
            where = Span(str(path), (header[0] + 1) if header else 1, 1, (header[0] + 1) if header else 1, 2)
            self.bag.error("E112", f"{path.name} does not start with 'function [outputs] = {name}(inputs)'", where)
            return None
        i, m = header
        lines[i] = ""  # keep the line numbers of the rest
        try:
            fscript = parse_text("\n".join(lines) + "\n", str(path))
        except ScriptError as exc:
            self.bag.errors.extend(exc.diagnostics)
            return None
        outputs = _split(m.group(1)) if m.group(1) is not None else _split(m.group(2))
        fn = _Function(name, str(path), _split(m.group(4)), outputs, fscript)
        self.loaded[name] = fn
        return fn

    # ---------------------------------------------------------------- expansion
    def call_of(self, s) -> tuple[str, list[str], list[str]] | None:
        """(function, input texts, output names) if ``s`` calls a GmatFunction."""
        if not isinstance(s, A.OtherCommand):
            return None
        if s.keyword in self.functions and not s.text.strip().rstrip(";").strip():
            return s.keyword, [], []
        if s.keyword != "CallFunction":
            return None
        m = _CALL.match(s.text)
        if m is None or m.group(2) not in self.functions:
            return None
        args = [a.strip() for a in (m.group(3) or "").split(",") if a.strip()]
        return m.group(2), args, _split(m.group(1))

    def block(self, stmts, depth: int = 0, scope=None) -> tuple:
        out = []
        for s in stmts:
            call = self.call_of(s)
            if call is not None:
                out.append(self._expand(s, *call, depth=depth, scope=scope))
                continue
            changes = {}
            for fname in ("body", "orelse"):
                if hasattr(s, fname) and isinstance(getattr(s, fname), tuple):
                    changes[fname] = self.block(getattr(s, fname), depth, scope)
            out.append(dataclasses.replace(s, **changes) if changes else s)
        return tuple(out)

    def _expand(self, s: A.OtherCommand, name: str, args: list[str], outs: list[str], depth: int, scope):
        span = s.span
        empty = A.ScriptBlock(s.label, (), span)
        if depth >= MAX_DEPTH:
            self.bag.error("E114", f"GMAT function '{name}' calls functions more than {MAX_DEPTH} deep", span)
            return empty
        fn = self._load(name, span)
        if fn is None:
            return empty
        if len(args) != len(fn.inputs) or len(outs) > len(fn.outputs):
            self.bag.error("E112", f"GMAT function '{name}' takes {len(fn.inputs)} input(s) and returns "
                                   f"{len(fn.outputs)} output(s); this call passes {len(args)} and asks for "
                                   f"{len(outs)}", span)
            return empty
        self.count += 1
        tag = f"@{name}{self.count}"
        caller = scope  # None: the main script; else (mangle, types) of the calling function
        ftypes: dict[str, str] = {}
        fdims: dict[str, tuple[int, ...]] = {}
        for st in fn.script.resources:
            if isinstance(st, A.Create):
                for cn in st.names:
                    ftypes[cn.name] = st.type_name
                    fdims[cn.name] = cn.dims
        fglobals: set[str] = set(self.globals)
        self._collect_globals(fn.script.mission, fglobals)
        local = set(ftypes) | set(fn.inputs) | set(fn.outputs)

        def caller_name(n: str) -> str:
            return caller[0](n) if caller else n

        def caller_type(n: str) -> str | None:
            return caller[1](n) if caller else self.types.get(n)

        def mangle(n: str) -> str:
            return n + tag if n in local else n

        def type_of(n: str) -> str | None:
            if n in local:
                return ftypes.get(n) or self.types.get(n + tag)
            return self.types.get(n)

        # inputs: by value into a fresh local of the argument's type
        pre: list = []
        resources: list = []
        for p, a in zip(fn.inputs, args):
            pspan = span
            if _NUMBER.match(a):
                self._create("Variable", p + tag, (), pspan, resources)
                pre.append(A.Assign(_name(p + tag, pspan), A.Number(float(a), a, pspan), pspan))
                continue
            if not _NAME.match(a) or caller_type(a) not in ("Variable", "Array", "String"):
                self.bag.error("E114", f"GMAT function '{name}': input '{a}' must be a number or the name of a "
                                       f"Variable, Array or String (declare other objects Global)", span)
                return empty
            t = caller_type(a)
            self._create(t, p + tag, self.dims.get(caller_name(a), ()), pspan, resources)
            pre.append(A.Assign(_name(p + tag, pspan), _name(caller_name(a), pspan), pspan))
        # the function's own objects and assignments
        for st in fn.script.resources:
            if isinstance(st, A.Create):
                names = tuple(dataclasses.replace(cn, name=cn.name + tag) for cn in st.names)
                resources.append(dataclasses.replace(st, names=names))
                for cn in names:
                    self.types[cn.name] = st.type_name
                    self.dims[cn.name] = cn.dims
            else:
                resources.append(self._rename(st, mangle))
        for o in fn.outputs:
            if o not in ftypes and o not in fn.inputs:
                self.bag.error("E102", f"GMAT function '{name}' returns '{o}', which it neither creates nor takes",
                               Span(fn.path, 1, 1, 1, 2))
                return empty
        self._check_visible(fn, local, fglobals)
        inner_scope = (mangle, type_of)
        body = self.block(tuple(self._rename(st, mangle) for st in fn.script.mission), depth + 1, inner_scope)
        post = [A.Assign(_name(caller_name(t), span), _name(o + tag, span), span) for t, o in zip(outs, fn.outputs)]
        self.new_resources.extend(resources)
        return A.ScriptBlock(s.label, tuple(pre) + body + tuple(post), span)

    def _create(self, t: str, n: str, dims, span, resources) -> None:
        resources.append(A.Create(t, span, (A.CreatedName(n, tuple(dims), span),), span))
        self.types[n] = t
        self.dims[n] = tuple(dims)

    def _check_visible(self, fn: _Function, local: set[str], fglobals: set[str]) -> None:
        from missionseq.model.schema import BUILTIN_OBJECTS

        seen: set[str] = set()

        def visit(node) -> None:
            if isinstance(node, A.Name):
                n = node.parts[0]
                if n in local or n in seen:
                    return
                t = self.types.get(n)
                ok = n in BUILTIN_OBJECTS or n in ("pi",) or (t is not None and (
                    n in fglobals or t in AUTOMATIC_GLOBAL_TYPES or t == "GmatFunction"))
                if not ok and t is not None:
                    seen.add(n)
                    self.bag.error("E102", f"GMAT function '{fn.name}' uses '{n}', which is not Global (add it "
                                           f"to a Global command)", node.span)
                return
            if isinstance(node, A.OtherCommand):
                return
            if dataclasses.is_dataclass(node):
                for f in dataclasses.fields(node):
                    visit(getattr(node, f.name))
            elif isinstance(node, tuple):
                for x in node:
                    visit(x)

        visit(fn.script.mission)

    def _rename(self, node, mangle):
        if isinstance(node, A.Name):
            first = mangle(node.parts[0])
            return node if first == node.parts[0] else dataclasses.replace(node, parts=(first,) + node.parts[1:])
        if isinstance(node, tuple):
            return tuple(self._rename(x, mangle) for x in node)
        if isinstance(node, A.OtherCommand) or not dataclasses.is_dataclass(node) or isinstance(node, Span):
            return node
        changes = {}
        for f in dataclasses.fields(node):
            v = getattr(node, f.name)
            if f.name in _NAME_FIELDS and isinstance(v, str):
                nv = mangle(v)
            elif isinstance(v, (tuple, A.Name)) or (dataclasses.is_dataclass(v) and not isinstance(v, Span)):
                nv = self._rename(v, mangle)
            else:
                continue
            if nv is not v:
                changes[f.name] = nv
        return dataclasses.replace(node, **changes) if changes else node


def _name(n: str, span: Span) -> A.Name:
    return A.Name((n,), (span,), span)


def expand_functions(script: A.Script) -> A.Script:
    """``script`` with every GMAT-function call expanded (unchanged if it calls none); raises
    :class:`ScriptError` for the problems listed in the module docstring."""
    ex = _Expander(script)
    if not ex.functions:
        return script
    mission = ex.block(script.mission)
    ex.bag.raise_if_errors()
    if not ex.count:
        return script
    files = tuple(script.files) + tuple(f.path for f in ex.loaded.values() if f is not None)
    return dataclasses.replace(script, resources=tuple(script.resources) + tuple(ex.new_resources),
                               mission=mission, files=files)
