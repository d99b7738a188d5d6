"""Modelica → explicit ODE: load a Modelica package with pymoca and solve it.

pymoca flattens a composed model into implicit residuals (``m*der(vz) - (...)``)
over the derivatives and the algebraic variables of every component.  This
module loads the package (one ``.mo`` file at a time, so that an error names
its file and line), flattens the requested model, sorts and solves the
residuals for ``der(x)`` and the algebraic variables, and returns an
:class:`ExplicitModel`: the public interface (top-level parameters, inputs,
states, outputs with units and descriptions) plus a CasADi function
``ode(t, x, u, p) -> (xdot, y)``.

Each kink of the equations — a ``max`` or ``min`` of two expressions, which
Modelica evaluates with events — becomes a branch held in a mode input of
``ode`` and an event indicator (:func:`event_form`): the equations are smooth
between events, and the FMU switches the branch at the indicator's root.

Only the subset needed by the plant is accepted: continuous-time equations
that can be solved one at a time, each linear in the unknown it determines.
Everything else (algebraic loops, ``when``, initial equations, dependent
top-level parameters) raises :class:`pyco.errors.BuildError` naming the
construct and, where it can be found, the file and line.

Every name, description and unit that reaches the generated C code or the
model description is checked here (:func:`check_text`): Modelica identifiers
(no quoted names), printable descriptions, unit strings of SI symbols.  A
violation is a one-line error naming the file and line.
"""

from __future__ import annotations

import logging
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import BuildError

__all__ = ["Variable", "ExplicitModel", "ModelicaLibrary", "load_library"]

#: Variable kinds of the exported interface, in value-reference order.
KINDS = ("parameter", "input", "state", "derivative", "output", "indicator")

#: a Modelica identifier as exported (quoted identifiers are refused): also a C identifier
IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
#: a unit string: SI symbols, digits, '.', '/' and '-'
UNIT = re.compile(r"[A-Za-z0-9./-]+\Z")


@dataclass(frozen=True)
class Variable:
    """One variable of the exported interface.

    ``kind`` is one of :data:`KINDS`; ``start`` is the default of a parameter
    or input (``None`` for states, derivatives, outputs and event indicators,
    whose values are calculated); ``state`` names the state of a derivative.
    ``min`` and ``max`` are the declared range (inclusive, as in Modelica and
    FMI); ``min_excluded`` marks a minimum at which the equations are
    singular (``m = 0`` when they divide by ``m``): the FMU refuses it too.
    """

    name: str
    kind: str
    unit: str | None
    description: str
    start: float | None = None
    state: str | None = None
    min: float | None = None
    max: float | None = None
    min_excluded: bool = False


@dataclass
class ExplicitModel:
    """An exported model: its interface and its equations as CasADi functions.

    ``ode(t, x, u, p, mode) -> (xdot, y, z)`` evaluates the derivatives, the
    outputs that are not states and the event indicators on the branches
    ``mode`` (1: the indicator is positive) of the kinks; ``start(p) -> x0``
    the initial states.  The order of ``x``, ``u``, ``p``, ``y`` and ``z`` is
    that of :attr:`states`, :attr:`inputs`, :attr:`parameters`,
    :attr:`outputs` and :attr:`indicators`.
    """

    name: str
    qualified_name: str
    description: str
    source_file: Path
    parameters: list[Variable]
    inputs: list[Variable]
    states: list[Variable]
    derivatives: list[Variable]
    outputs: list[Variable]
    ode: Any  # casadi.Function
    start: Any  # casadi.Function
    experiment: dict = field(default_factory=dict)
    indicators: list[Variable] = field(default_factory=list)

    @property
    def variables(self) -> list[Variable]:
        """All interface variables in value-reference order (time excluded)."""
        return self.parameters + self.inputs + self.states + self.derivatives + self.outputs + self.indicators


@dataclass
class ModelicaLibrary:
    """Parsed Modelica sources: the merged pymoca tree and where each class lives."""

    root: Path
    tree: Any  # pymoca tree
    class_files: dict[str, Path]
    class_types: dict[str, tuple[str, bool]]  # full name -> (restriction, partial)

    def exported_models(self) -> list[str]:
        """Non-partial ``model`` classes directly inside a top-level package."""
        names = []
        for full, (kind, partial) in self.class_types.items():
            parts = full.split(".")
            if (
                kind == "model"
                and not partial
                and len(parts) == 2
                and self.class_types.get(parts[0], ("",))[0] == "package"
            ):
                names.append(full)
        return names

    def resolve(self, name: str) -> str:
        """Full class name of ``name`` (a short exported name or a qualified one)."""
        if name in self.class_types:
            kind, partial = self.class_types[name]
            if kind not in ("model", "block") or partial:
                raise BuildError(f"{name} is a {'partial ' if partial else ''}{kind}, not a model that can be exported")
            return name
        matches = [full for full in self.exported_models() if full.split(".")[-1] == name]
        if len(matches) == 1:
            return matches[0]
        short = ", ".join(full.split(".")[-1] for full in self.exported_models())
        raise BuildError(f"unknown model {name!r} in {self.root} (exported models: {short})")

    def file_of(self, full_name: str) -> Path:
        """File defining ``full_name`` (or its closest enclosing class)."""
        parts = full_name.split(".")
        while parts:
            f = self.class_files.get(".".join(parts))
            if f is not None:
                return f
            parts.pop()
        return self.root


def _display(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def load_library(root: str | Path) -> ModelicaLibrary:
    """Parse every ``.mo`` file under ``root`` and merge them into one tree.

    Raises
    ------
    BuildError
        If ``root`` holds no Modelica file or a file has a syntax error
        (the message names the file, line and column).
    """
    from pymoca import parser  # lazy: antlr import is slow

    logging.getLogger("pymoca").setLevel(logging.ERROR)
    root = Path(root)
    if not root.is_dir():
        raise BuildError(f"Modelica folder {root} does not exist")
    files = sorted(root.rglob("*.mo"))
    if not files:
        raise BuildError(f"no Modelica (.mo) files in {root}")
    tree = None
    class_files: dict[str, Path] = {}
    class_types: dict[str, tuple[str, bool]] = {}
    for path in files:
        text = path.read_text(encoding="utf-8")
        try:
            parsed = parser.parse(text, bypass_cache=True)
        except parser.ModelicaSyntaxError as exc:
            _, line, col, *_ = exc.args[1]
            raise BuildError(f"{_display(path)}:{line}:{col}: Modelica syntax error: {exc.args[0]}") from None
        except Exception as exc:  # pymoca rejects a construct while building its AST
            raise BuildError(f"{_display(path)}: pymoca cannot parse this file: {exc}") from None
        _index_file(parsed, text, path, class_files, class_types)
        if tree is None:
            tree = parsed
        else:
            tree.extend(parsed)
    return ModelicaLibrary(root, tree, class_files, class_types)


_WITHIN = re.compile(r"^\s*within\s*([\w.]*)\s*;", re.MULTILINE)


_BUILTIN_CLASSES = {"Real", "Integer", "Boolean", "String", "StateSelect", "Clock", "AssertionLevel"}


def _index_file(parsed, text: str, path: Path, class_files, class_types):
    """Record the classes ``path`` defines (below its ``within`` prefix)."""
    m = _WITHIN.search(text)
    prefix = [p for p in (m.group(1).split(".") if m else []) if p]
    node, full = parsed, ""
    for part in prefix:
        node = node.classes[part]
        full = f"{full}{part}."
        class_types.setdefault(full[:-1], ("package", False))
    _index_classes(node, full, path, class_files, class_types)


def _index_classes(node, prefix, path, class_files, class_types):
    for name, cls in node.classes.items():
        full = f"{prefix}{name}"
        if not prefix and name in _BUILTIN_CLASSES:
            continue
        if not IDENTIFIER.match(name):  # a quoted name: it would reach C and XML
            line = next(
                (n for n, text in enumerate(path.read_text(encoding="utf-8").splitlines(), 1) if name in text), 1
            )
            raise BuildError(
                f"{_display(path)}:{line}: class name {ascii(name)} is not allowed "
                "in an FMU: use a Modelica identifier of letters, digits and '_' "
                "(no quoted names)"
            )
        class_files.setdefault(full, path)
        class_types[full] = (cls.type, bool(cls.partial))
        _index_classes(cls, f"{full}.", path, class_files, class_types)


def declaration_order(lib: ModelicaLibrary, full_name: str) -> list[str]:
    """Names of the components of a class, inherited ones first (as declared)."""
    cls = _find_class(lib, full_name)
    names: list[str] = []
    for ext in cls.extends:
        base = _resolve_class_name(
            lib, full_name, ext.component.name if hasattr(ext.component, "name") else str(ext.component)
        )
        if base:
            names += [n for n in declaration_order(lib, base) if n not in names]
    names += [n for n in cls.symbols if n not in names]
    return names


def _resolve_class_name(lib: ModelicaLibrary, scope: str, name: str) -> str | None:
    parts = scope.split(".")
    while parts:
        candidate = ".".join(parts[:-1] + [name]) if len(parts) > 1 else name
        if candidate in lib.class_types:
            return candidate
        parts.pop()
    return name if name in lib.class_types else None


# --------------------------------------------------------------------------- errors
_KNOWN_FUNCTIONS = r"(?:der|abs|max|min|sin|cos|tan|exp|log|sqrt|sign)"


def _locate(lib: ModelicaLibrary, full_name: str, pattern: str) -> str:
    """``file:line`` of the first match of ``pattern`` in the model's files."""
    candidates = [lib.file_of(full_name)] + sorted(set(lib.class_files.values()))
    for path in candidates:
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            code = line.split("//")[0]
            code = re.sub(r'"[^"]*"', '""', code)
            if re.search(pattern, code):
                return f"{_display(path)}:{number}"
    return _display(lib.file_of(full_name))


def _translation_error(lib: ModelicaLibrary, full_name: str, exc: Exception) -> BuildError:
    msg = str(exc.args[0]) if exc.args else type(exc).__name__
    m = re.match(r"Unknown function (\S+)", msg)
    if m:
        func = m.group(1)
        where = _locate(lib, full_name, rf"\b{re.escape(func)}\s*\(")
        return BuildError(
            f"{where}: function {func}() is outside the Modelica subset pymoca translates (model {full_name})"
        )
    if isinstance(exc, KeyError):
        name = msg.split(".")[-1]
        where = _locate(lib, full_name, rf"(?<![\w.]){re.escape(msg)}\b|\b{re.escape(name)}\b")
        return BuildError(
            f"{where}: unknown or unresolved name {msg!r} in model {full_name} "
            "(note: pymoca does not resolve short-class connectors such as "
            "'connector RealInput = input Real'; declare input/output Real)"
        )
    for construct in ("when", "algorithm", "connect", "initial equation"):
        pattern = rf"^\s*{construct}\b" if construct != "connect" else r"\bconnect\s*\("
        where = _locate(lib, full_name, pattern)
        if re.match(r"^.*:\d+$", where):
            return BuildError(
                f"{where}: pymoca cannot translate model {full_name} "
                f"(construct '{construct}' is outside the supported subset): {msg}"
            )
    return BuildError(f"{_display(lib.file_of(full_name))}: pymoca cannot translate model {full_name}: {msg}")


# --------------------------------------------------------------------------- translation
class _Symbols:
    """What the flattened class says about its names: units, descriptions, bounds (one translation)."""

    def __init__(self, lib: ModelicaLibrary, full_name: str, meta):
        self.lib, self.full_name, self.meta = lib, full_name, meta  # meta: name -> ast.Symbol, in declaration order

    def unit(self, n):
        value = getattr(getattr(self.meta.get(n), "unit", None), "value", None)
        return value if isinstance(value, str) and value else None

    def description(self, n):
        sym = self.meta.get(n)
        return modelica_string((sym.comment or "").strip()) if sym is not None else ""

    def range(self, n):
        sym, bounds = self.meta.get(n), []
        for attr in ("min", "max"):
            value = getattr(getattr(sym, attr, None), "value", None)
            if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
                where = _find_text(self.lib, self.full_name, n)
                raise BuildError(f"{where}: the {attr} of {ascii(n)} must be a literal number")
            bounds.append(None if value is None or math.isinf(float(value)) else float(value))
        return bounds


def _public(n: str) -> bool:
    return "." not in n and "[" not in n


def _flatten(lib: ModelicaLibrary, full_name: str):
    """Phase 1: flatten with pymoca and generate the CasADi model; ``(flat class, model)``."""
    from pymoca import tree as pmtree
    from pymoca.backends.casadi import generator

    check_class_name(lib, full_name)
    try:
        flat = pmtree.flatten(lib.tree, full_name)
        model = generator.generate(lib.tree, full_name)
    except BuildError:
        raise
    except Exception as exc:
        raise _translation_error(lib, full_name, exc) from None
    return next(iter(flat.classes.values())), model


def _check_supported(model, full_name: str, src: str) -> list:
    """Phase 2: refuse what the export does not support; the public inputs."""
    if model.initial_equations:
        raise BuildError(
            f"{src}: model {full_name}: initial equations are not supported; "
            "give states a start value (fixed=true) from a parameter"
        )
    for attr in ("delay_states", "discrete_states"):
        if getattr(model, attr, None):
            raise BuildError(f"{src}: model {full_name}: {attr.replace('_', ' ')} are not supported")
    for v in list(model.states) + list(model.alg_states) + list(model.inputs):
        if v.python_type is not float or v.symbol.numel() != 1:
            raise BuildError(
                f"{src}: model {full_name}: variable {v.symbol.name()} is not a "
                "scalar Real (only scalar Real variables are supported)"
            )
    inputs = [v for v in model.inputs if _public(v.symbol.name())]
    if len(inputs) != len(model.inputs):
        hidden = [v.symbol.name() for v in model.inputs if not _public(v.symbol.name())]
        raise BuildError(f"{src}: model {full_name}: inputs of components are not connected: " + ", ".join(hidden))
    return inputs


def _parameter(v, lib, full_name, src, free_params, bound) -> None:
    import casadi as ca

    pname, value = v.symbol.name(), v.value
    if isinstance(value, ca.MX):
        if ca.depends_on(value, v.symbol):
            short = pname.split(".")[-1]
            where = _locate(lib, full_name, rf"\b{re.escape(short)}\s*=\s*{re.escape(short)}\b")
            raise BuildError(
                f"{where}: parameter {pname} is bound to itself (pymoca resolves the "
                f"modifier '{short}={short}' inside the component): give the component "
                "parameter a different name"
            )
        if _public(pname):
            raise BuildError(
                f"{src}: model {full_name}: parameter {pname} is bound to an "
                "expression of other parameters; exported parameters must have "
                "literal values"
            )
        bound[pname] = (v.symbol, value)
        return
    value = float(value)
    if math.isnan(value):
        raise BuildError(f"{src}: model {full_name}: parameter {pname} has no value")
    if _public(pname):
        free_params.append((v.symbol, value))
    else:
        bound[pname] = (v.symbol, ca.MX(value))


def _parameters(model, lib, full_name, src):
    """Phase 3: top-level parameters are free, component ones bound to them (substituted until only free remain).

    Returns ``(free_params, bound_syms, bound_vals)``.
    """
    import casadi as ca

    free_params: list = []
    bound: dict = {}
    for v in model.parameters:
        _parameter(v, lib, full_name, src, free_params, bound)
    bound_syms = [s for s, _ in bound.values()]
    bound_vals = [e for _, e in bound.values()]
    for _ in range(len(bound) + 1):
        if not bound_syms or not ca.depends_on(ca.vertcat(*bound_vals), ca.vertcat(*bound_syms)):
            break
        bound_vals = ca.substitute(bound_vals, bound_syms, bound_vals)
    else:
        raise BuildError(f"{src}: model {full_name}: cyclic parameter bindings")
    return free_params, bound_syms, bound_vals


def _substituted(e, bound_syms, bound_vals):
    import casadi as ca

    return ca.substitute(e, ca.vertcat(*bound_syms), ca.vertcat(*bound_vals)) if bound_syms else e


def _solve(model, ders, algs, bound_syms, bound_vals, full_name, src) -> dict:
    """Phase 4: sort and solve the residuals, one equation and one unknown at a time."""
    residuals = [_substituted(e, bound_syms, bound_vals) for e in model.equations]
    unknowns = ders + algs
    if len(residuals) != len(unknowns):
        missing = ", ".join(u.name() for u in unknowns)
        raise BuildError(
            f"{src}: model {full_name} is not balanced: {len(residuals)} equations "
            f"for {len(unknowns)} unknowns ({missing})"
        )
    return _solve_triangular(residuals, unknowns, full_name, src)


def _states(model, solution, names: _Symbols, declared, bound_syms, bound_vals):
    """Phase 5: public names of the states (a state aliased by a top-level variable takes its name), in
    declaration order, with their start expressions; ``(states, ders, state_vars, x0_exprs)``."""
    import casadi as ca

    states = [v.symbol for v in model.states]
    ders = [v.symbol for v in model.der_states]
    alg_names = [v.symbol.name() for v in model.alg_states]
    alias: dict[str, str] = {}
    for x in states:
        for n in alg_names:
            if _public(n) and n not in alias.values() and ca.is_equal(solution[n], x, 2):
                alias[x.name()] = n
                break
    state_vars = []
    for x in states:
        n = alias.get(x.name(), x.name())
        unit = names.unit(n) or names.unit(x.name())
        state_vars.append(Variable(n, "state", unit, names.description(n) or names.description(x.name())))
    order = sorted(
        range(len(states)),
        key=lambda i: declared.index(state_vars[i].name) if state_vars[i].name in declared else len(declared) + i,
    )
    x0_exprs = []
    for v in (model.states[i] for i in order):
        start = v.start
        if isinstance(start, ca.MX):
            start = _substituted(start, bound_syms, bound_vals)
        else:
            start = ca.MX(float(getattr(start, "value", start)))
        x0_exprs.append(start)
    return [states[i] for i in order], [ders[i] for i in order], [state_vars[i] for i in order], x0_exprs


def _outputs(names: _Symbols, declared, state_vars, algs, full_name, src) -> list[str]:
    """Phase 6: the public outputs (not states), each determined by an equation."""
    state_names = {sv.name for sv in state_vars}
    outputs = [n for n in declared if _public(n) and "output" in names.meta[n].prefixes and n not in state_names]
    out_syms = {s.name() for s in algs}
    for n in outputs:
        if n not in out_syms:
            raise BuildError(f"{src}: model {full_name}: output {n} is not determined by an equation")
    return outputs


def _interface(names: _Symbols, declared, free_params, inputs, outputs, state_vars):
    """Phase 7: the exported variables with units, descriptions and bounds; ``(params, inputs, outputs)``."""

    def var(n, causality, **kw):
        lo, hi = names.range(n)
        return Variable(n, causality, names.unit(n), names.description(n), min=lo, max=hi, **kw)

    def by_declaration(v):
        return declared.index(v.name)

    param_vars = sorted((var(s.name(), "parameter", start=val) for s, val in free_params), key=by_declaration)
    input_vars = sorted(
        (var(v.symbol.name(), "input", start=_start_value(v.start)) for v in inputs), key=by_declaration
    )
    output_vars = [Variable(n, "output", names.unit(n), names.description(n)) for n in outputs]
    for v in param_vars + input_vars + state_vars + output_vars:
        if not v.description:
            where = _locate(names.lib, names.full_name, rf"\b{re.escape(v.name)}\b")
            raise BuildError(f"{where}: variable {v.name} of {names.full_name} has no description string")
    return param_vars, input_vars, output_vars


def _functions(model, solution, parts, full_name, src):
    """Phase 8: the CasADi functions ``ode(t, x, u, p) -> (xdot, y)`` and ``start(p) -> x0``, expanded."""
    import casadi as ca

    states, ders, x0_exprs, free_params, inputs, param_vars, input_vars, outputs = parts
    psym = {s.name(): s for s, _ in free_params}
    p = ca.vertcat(*[psym[v.name] for v in param_vars]) if param_vars else ca.MX(0, 1)
    u = (
        ca.vertcat(*[next(i.symbol for i in inputs if i.symbol.name() == v.name) for v in input_vars])
        if input_vars
        else ca.MX(0, 1)
    )
    t, x = model.time, ca.vertcat(*states)
    xdot = ca.vertcat(*[solution[d.name()] for d in ders])
    y = ca.vertcat(*[solution[n] for n in outputs]) if outputs else ca.MX(0, 1)
    short = full_name.split(".")[-1]
    ode_mx = ca.Function(f"{short}_ode", [t, x, u, p], [xdot, y], ["t", "x", "u", "p"], ["xdot", "y"])
    start_mx = ca.Function(f"{short}_start", [p], [ca.vertcat(*x0_exprs)], ["p"], ["x0"])
    try:
        ode = ode_mx.expand()
        start_fn = start_mx.expand()
    except Exception as exc:  # pragma: no cover - defensive
        raise BuildError(f"{src}: model {full_name}: CasADi cannot expand the equations: {exc}") from None
    free = ode.free_sx() if hasattr(ode, "free_sx") else []
    if len(free):
        raise BuildError(
            f"{src}: model {full_name}: equations depend on unknown symbols " + ", ".join(str(f) for f in free)
        )
    return ode, start_fn, (t, x, u, p)


def translate(lib: ModelicaLibrary, name: str) -> ExplicitModel:
    """Flatten model ``name`` of ``lib`` and solve it into an :class:`ExplicitModel`.

    The phases, in order: flatten (:func:`_flatten`), refuse the unsupported
    (:func:`_check_supported`), bind the parameters (:func:`_parameters`),
    solve the equations (:func:`_solve`), name and order the states
    (:func:`_states`), the outputs (:func:`_outputs`) and the interface
    (:func:`_interface`), build the functions (:func:`_functions`), then the
    event form, the indicators and the text checks.

    Raises
    ------
    BuildError
        Unknown model, a name or function pymoca cannot resolve, or equations
        outside the supported subset.
    """
    import casadi as ca

    full_name = lib.resolve(name)
    src = _display(lib.file_of(full_name))
    flat_class, model = _flatten(lib, full_name)
    names = _Symbols(lib, full_name, flat_class.symbols)
    inputs = _check_supported(model, full_name, src)
    algs = [v.symbol for v in model.alg_states]
    free_params, bound_syms, bound_vals = _parameters(model, lib, full_name, src)
    solution = _solve(model, [v.symbol for v in model.der_states], algs, bound_syms, bound_vals, full_name, src)
    declared = declaration_order(lib, full_name)
    declared = [n for n in declared if n in names.meta] + [n for n in names.meta if n not in declared]
    states, ders, state_vars, x0_exprs = _states(model, solution, names, declared, bound_syms, bound_vals)
    der_vars = [
        Variable(
            f"der({sv.name})", "derivative", _derivative_unit(sv.unit), f"Time derivative of {sv.name}", state=sv.name
        )
        for sv in state_vars
    ]
    outputs = _outputs(names, declared, state_vars, algs, full_name, src)
    param_vars, input_vars, output_vars = _interface(names, declared, free_params, inputs, outputs, state_vars)
    parts = (states, ders, x0_exprs, free_params, inputs, param_vars, input_vars, outputs)
    ode, start_fn, (t, x, u, p) = _functions(model, solution, parts, full_name, src)
    ode, n_kinks = event_form(ode)
    alg_names = [s.name() for s in algs]
    alg_fn = ca.Function("alg", [t, x, u, p], [ca.vertcat(*[solution[n] for n in alg_names])]) if alg_names else None
    public_names = {v.name for v in (*param_vars, *input_vars, *state_vars, *der_vars, *output_vars)}
    indicator_vars = _name_indicators(
        ode, n_kinks, alg_fn, alg_names, param_vars, input_vars, names.meta, declared, public=public_names
    )
    param_vars = _excluded_minima(ode, start_fn, param_vars, input_vars)
    result = ExplicitModel(
        name=full_name.split(".")[-1],
        qualified_name=full_name,
        description=modelica_string((flat_class.comment or "").strip() or _class_comment(lib, full_name)),
        source_file=lib.file_of(full_name),
        parameters=param_vars,
        inputs=input_vars,
        states=state_vars,
        derivatives=der_vars,
        outputs=output_vars,
        ode=ode,
        start=start_fn,
        experiment=_experiment(lib, full_name),
        indicators=indicator_vars,
    )
    check_text(lib, full_name, result)
    return result


# --------------------------------------------------------------------------- events
def event_form(ode):
    """``ode(t, x, u, p) -> (xdot, y)`` as ``(t, x, u, p, mode) -> (xdot, y, z)``.

    Every ``fmax(a, b)`` / ``fmin(a, b)`` of the expanded equations whose
    arguments are not both constant becomes ``if_else(mode_k, a, b)`` (resp.
    ``b, a``) with the event indicator ``z_k = a - b``: ``mode_k = 1`` is the
    branch taken while ``z_k > 0``.  The rewrite walks the algorithm of the
    SX function instruction by instruction, so every other operation is kept
    as it is.  Returns the new function and the number of kinks.
    """
    import casadi as ca

    ins = ode.sx_in()
    outs = ode.call(ins)
    g = ca.Function("g", ins, ca.cse(outs) if hasattr(ca, "cse") else outs)
    work: dict[int, Any] = {}
    new_outs = [ca.SX.zeros(g.sparsity_out(i)) for i in range(g.n_out())]
    modes: list[Any] = []
    indicators: list[Any] = []
    for k in range(g.n_instructions()):
        op, o, i = g.instruction_id(k), g.instruction_output(k), g.instruction_input(k)
        if op == ca.OP_CONST:
            work[o[0]] = ca.SX(g.instruction_constant(k))
        elif op == ca.OP_INPUT:
            work[o[0]] = ins[i[0]][i[1]]
        elif op == ca.OP_OUTPUT:
            new_outs[o[0]][o[1]] = work[i[0]]
        elif op in (ca.OP_FMAX, ca.OP_FMIN) and not (work[i[0]].is_constant() and work[i[1]].is_constant()):
            a, b = work[i[0]], work[i[1]]
            mode = ca.SX.sym(f"mode_{len(modes)}")
            modes.append(mode)
            indicators.append(a - b)
            work[o[0]] = ca.if_else(mode, a, b) if op == ca.OP_FMAX else ca.if_else(mode, b, a)
        elif len(i) == 2:
            work[o[0]] = ca.SX.binary(op, work[i[0]], work[i[1]])
        elif len(i) == 1:
            work[o[0]] = ca.SX.unary(op, work[i[0]])
        else:  # pragma: no cover - SX has unary and binary operations only
            raise BuildError(f"CasADi operation {op} with {len(i)} arguments is not supported")
    mode = ca.vertcat(*modes) if modes else ca.SX(0, 1)
    z = ca.vertcat(*indicators) if indicators else ca.SX(0, 1)
    t, x, u, p = ins
    f = ca.Function(ode.name(), [t, x, u, p, mode], new_outs + [z], ["t", "x", "u", "p", "mode"], ["xdot", "y", "z"])
    return f, len(modes)


def _sample_points(param_vars, input_vars, n_x, count=4):
    """Deterministic sample points (t, x, u, p) around the defaults."""
    import numpy as np

    rng = np.random.default_rng(20240611)
    p0 = np.array([v.start for v in param_vars], dtype=float)
    u0 = np.array([v.start for v in input_vars], dtype=float)
    for _ in range(count):
        yield (
            rng.uniform(0.1, 10.0),
            rng.uniform(-3.0, 3.0, n_x),
            u0 * (1 + 0.2 * rng.uniform(-1, 1, u0.size)) + rng.uniform(-1, 1, u0.size),
            p0 * (1 + 0.2 * rng.uniform(-1, 1, p0.size)) + 0.1 * rng.uniform(0, 1, p0.size),
        )


def _name_indicators(ode, n_kinks, alg_fn, alg_names, param_vars, input_vars, meta, declared, public=()):
    """Variables of the event indicators: each is named after the algebraic variable of the
    model it equals (at sample points), e.g. the argument of the clip ``max(thrust_available,
    0)``, else ``_eventIndicator<k>``.  A name of the public interface (``public``: an output
    such as ``v_air`` equal to ``drag.v_air``) is not taken: the indicator is a variable of its
    own, named after the component's variable."""
    import numpy as np

    if not n_kinks:
        return []
    n_x = ode.size1_in(1)
    points = list(_sample_points(param_vars, input_vars, n_x))
    zs = np.array([np.array(ode(t, x, u, p, np.ones(n_kinks))[2]).ravel() for t, x, u, p in points])
    algs = np.array(
        [np.array(alg_fn(t, x, u, p)).ravel() if alg_fn is not None else np.zeros(0) for t, x, u, p in points]
    )
    order = sorted(
        (j for j in range(len(alg_names)) if alg_names[j] not in public),
        key=lambda j: declared.index(alg_names[j]) if alg_names[j] in declared else len(declared) + j,
    )
    result: list[Variable] = []
    for k in range(n_kinks):
        match = next((j for j in order if np.allclose(algs[:, j], zs[:, k], rtol=1e-10, atol=1e-12)), None)
        if match is not None:
            name = alg_names[match]
            sym = meta.get(name)
            unit = getattr(getattr(sym, "unit", None), "value", None) or None
            text = (getattr(sym, "comment", "") or "").strip()
            description = f"{text} (event indicator: a kink of the equations switches at its zero)"
        else:
            name, unit = f"_eventIndicator{k + 1}", None
            description = "Event indicator of a max/min of the equations (switches at its zero)"
        if any(v.name == name for v in result):
            name = f"_eventIndicator{k + 1}"
        result.append(Variable(name, "indicator", unit if isinstance(unit, str) else None, description))
    return result


def _excluded_minima(ode, start_fn, param_vars, input_vars):
    """Mark each parameter minimum at which the equations are not finite as excluded.

    The equations are evaluated at sample points with the parameter at its
    minimum (the others around their defaults): ``m`` with ``min = 0`` divides
    the equations by zero, so ``m = 0`` is refused although FMI minima are
    inclusive.
    """
    import dataclasses

    import numpy as np

    n_x, n_z = ode.size1_in(1), ode.size1_in(4)
    result = []
    for index, v in enumerate(param_vars):
        excluded = False
        if v.min is not None:
            for t, x, u, p in _sample_points(param_vars, input_vars, n_x):
                p = p.copy()
                p[index] = v.min
                values = [np.array(r).ravel() for r in ode(t, x, u, p, np.ones(n_z))]
                if not all(np.all(np.isfinite(r)) for r in values):
                    excluded = True
                    break
        result.append(dataclasses.replace(v, min_excluded=excluded))
    return result


# --------------------------------------------------------------------------- names
def _find_text(lib: ModelicaLibrary, full_name: str, text: str) -> str:
    """``file:line`` of the first line holding ``text`` (or its first line) in the model's files."""
    needle = (text.splitlines() or [text])[0].strip() or text
    bare = needle.split(".")[-1]
    candidates = [lib.file_of(full_name)] + sorted(set(lib.class_files.values()))
    for pattern in (needle, bare):
        for path in candidates:
            for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                if pattern and pattern in line:
                    return f"{_display(path)}:{number}"
    return f"{_display(lib.file_of(full_name))}:1"


def _refuse(lib: ModelicaLibrary, full_name: str, text: str, what: str, rule: str):
    where = _find_text(lib, full_name, text)
    raise BuildError(f"{where}: {what} {ascii(text)} is not allowed in an FMU: {rule} (model {ascii(full_name)})")


def check_class_name(lib: ModelicaLibrary, full_name: str) -> None:
    """Refuse a class name that is not a plain Modelica identifier (it becomes the FMU's model
    identifier: C function and file names)."""
    for part in full_name.split("."):
        if not IDENTIFIER.match(part):
            _refuse(
                lib,
                full_name,
                part,
                "class name",
                "use a Modelica identifier of letters, digits and '_' (no quoted names)",
            )


def check_text(lib: ModelicaLibrary, full_name: str, model: ExplicitModel) -> None:
    """Refuse any name, description or unit that may not reach C or XML as it is.

    Names (the model's qualified name and every exported variable) must be
    Modelica identifiers without quotes — also C identifiers and FMI
    structured names; descriptions printable text on one line; units SI
    symbols.  The error is one line naming the file and line, and shows the
    offending text escaped (``ascii``).
    """
    from .description import si_base_units

    def fail(text, what, rule):
        _refuse(lib, full_name, text, what, rule)

    check_class_name(lib, full_name)
    if not model.description.isprintable():
        fail(model.description, "description", "printable text on one line")
    for v in model.variables:
        name = v.state if v.kind == "derivative" and v.state is not None else v.name
        if not all(IDENTIFIER.match(part) for part in name.split(".")):
            fail(name, "variable name", "use Modelica identifiers of letters, digits and '_' (no quoted names)")
        if not v.description.isprintable():
            fail(v.description, f"description of {name}", "printable text on one line")
        if v.unit is not None:
            try:
                ok = bool(UNIT.match(v.unit)) and si_base_units(v.unit) is not None
            except ValueError:
                ok = False
            if not ok:
                fail(v.unit, f"unit of {name}", "SI unit symbols with '.', '/' and exponents")
        for value, what in ((v.start, "start"), (v.min, "min"), (v.max, "max")):
            if value is not None and not math.isfinite(value):
                fail(name, f"{what} value of", "a finite number")
        if v.start is not None and ((v.min is not None and v.start < v.min) or (v.max is not None and v.start > v.max)):
            fail(name, "start value of", f"within [{v.min}, {v.max}]")
        if v.start is not None and v.min_excluded and v.start == v.min:
            fail(name, "start value of", f"greater than its minimum {v.min} (the equations are singular there)")


def _solve_triangular(residuals, unknowns, full_name, src):
    """Solve ``residuals == 0`` for ``unknowns``, one equation at a time.

    Each step takes an equation in which exactly one unknown is still unsolved
    and which is linear in it.  Returns ``{name: expression}`` in terms of
    time, states, inputs and parameters.
    """
    import casadi as ca

    eqs = dict(enumerate(residuals))
    unsolved = {u.name(): u for u in unknowns}
    solution: dict[str, Any] = {}
    while eqs:
        progress = False
        for i in list(eqs):
            deps = [n for n, v in unsolved.items() if ca.depends_on(eqs[i], v)]
            if len(deps) > 1:
                continue
            if not deps:
                raise BuildError(
                    f"{src}: model {full_name}: equation 0 = {residuals[i]} "
                    "determines no unknown (redundant or over-determined equations)"
                )
            name = deps[0]
            v = unsolved.pop(name)
            jac = ca.jacobian(eqs[i], v)
            if ca.depends_on(jac, v):
                raise BuildError(
                    f"{src}: model {full_name}: equation 0 = {residuals[i]} is "
                    f"nonlinear in {name}; only equations linear in the "
                    "variable they determine are supported"
                )
            value = ca.simplify(-ca.substitute(eqs[i], v, ca.MX(0)) / jac)
            del eqs[i]
            for j in eqs:
                eqs[j] = ca.substitute(eqs[j], v, value)
            for n in solution:
                solution[n] = ca.substitute(solution[n], v, value)
            solution[name] = value
            progress = True
        if not progress:
            names = ", ".join(unsolved)
            raise BuildError(
                f"{src}: model {full_name}: algebraic loop among {names}; only "
                "equations that can be solved one at a time are supported"
            )
    return solution


_ESCAPES = {
    "'": "'",
    '"': '"',
    "?": "?",
    "\\": "\\",
    "a": "\a",
    "b": "\b",
    "f": "\f",
    "n": "\n",
    "r": "\r",
    "t": "\t",
    "v": "\v",
}


def modelica_string(text: str) -> str:
    """The value of a Modelica string literal's text (pymoca keeps its escape sequences)."""
    return re.sub(r"\\(.)", lambda m: _ESCAPES.get(m.group(1), m.group(0)), text)


def _start_value(start) -> float:
    value = getattr(start, "value", start)
    try:
        value = float(value)
    except (TypeError, ValueError):
        value = 0.0
    return 0.0 if math.isnan(value) else value


def _derivative_unit(unit: str | None) -> str | None:
    if not unit:
        return None
    m = re.fullmatch(r"(.*)/s(\d*)", unit)
    if m:
        return f"{m.group(1)}/s{int(m.group(2) or 1) + 1}"
    return f"{unit}/s"


def _find_class(lib: ModelicaLibrary, full_name: str):
    node = lib.tree
    for part in full_name.split("."):
        node = node.classes[part]
    return node


def _class_comment(lib: ModelicaLibrary, full_name: str) -> str:
    return (_find_class(lib, full_name).comment or "").strip()


def _experiment(lib: ModelicaLibrary, full_name: str) -> dict:
    """The ``experiment`` annotation of the class (or of a base class) as a dict."""
    cls = _find_class(lib, full_name)
    ann = cls.annotation
    result = {}
    for arg in getattr(ann, "arguments", []) or []:
        mod = arg.value
        if getattr(mod.component, "name", None) != "experiment":
            continue
        for sub in mod.modifications:
            for a in getattr(sub, "arguments", []):
                key = a.value.component.name
                val = getattr(a.value.modifications[0], "value", None)
                if isinstance(val, (int, float)):
                    result[key] = float(val)
    return result
