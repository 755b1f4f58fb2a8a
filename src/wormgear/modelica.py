"""Python-side tools for the Modelica package WormGear.mo: list its classes, read the
experiment annotations of its examples, and simulate its models with rumoca.

The class listing is a small tokenizer over the Modelica source (comments and strings
skipped, class headers and matching ``end Name;`` tracked), so it needs nothing but the
file. rumoca is imported only by the functions that compile or simulate.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import pathlib
import re

from . import fmubuild

ROOT = fmubuild.REPO
PACKAGE_FILE = ROOT / "WormGear.mo"

_CLASS_KEYWORDS = {"class", "model", "block", "connector", "record", "type", "package", "function"}
_PREFIXES = {"partial", "encapsulated", "final", "replaceable", "redeclare", "inner", "outer",
             "expandable", "pure", "impure", "operator"}
_TOKEN = re.compile(r"""
    (?P<ws>\s+)
  | (?P<line_comment>//[^\n]*)
  | (?P<block_comment>/\*.*?\*/)
  | (?P<string>"(?:\\.|[^"\\])*")
  | (?P<qident>'(?:\\.|[^'\\])*')
  | (?P<number>\d+\.?\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?)
  | (?P<ident>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<op>==|<>|<=|>=|:=|\.\+|\.-|\.\*|\./|\.\^|[-+*/^=<>(){}\[\],;:.])
""", re.VERBOSE | re.DOTALL)


@dataclasses.dataclass
class ModelicaClass:
    name: str                 # fully qualified, e.g. "WormGear.Examples.WormDrivesSun"
    restriction: str          # model, block, package, function, ...
    partial: bool
    short: bool               # short class definition (type X = ...)
    experiment: dict          # StopTime, Interval, Tolerance, StartTime if annotated
    line: int
    documented: bool = False  # has a Documentation annotation of its own


def tokenize(source: str):
    """(kind, text, line) for every significant token; raises on a character it cannot read."""
    pos, line = 0, 1
    while pos < len(source):
        m = _TOKEN.match(source, pos)
        if not m:
            raise ValueError(f"cannot tokenize line {line}: {source[pos:pos + 30]!r}")
        kind, text = m.lastgroup, m.group()
        if kind not in ("ws", "line_comment", "block_comment"):
            yield kind, text, line
        line += text.count("\n")
        pos = m.end()


def list_classes(path: pathlib.Path | str = PACKAGE_FILE) -> list[ModelicaClass]:
    """Every class defined in the file, in source order, with its experiment annotation."""
    tokens = list(tokenize(pathlib.Path(path).read_text()))
    classes: list[ModelicaClass] = []
    stack: list[ModelicaClass] = []
    i = 0
    while i < len(tokens):
        kind, text, line = tokens[i]
        if kind == "ident" and text == "end" and i + 1 < len(tokens):
            nxt = tokens[i + 1][1]
            if stack and nxt == stack[-1].name.rsplit(".", 1)[-1]:
                stack.pop()
                i += 2
                continue
        if kind == "ident" and text in _CLASS_KEYWORDS:
            # a class header: look back over the prefixes, then read the name
            j, partial = i - 1, False
            while j >= 0 and tokens[j][0] == "ident" and tokens[j][1] in _PREFIXES:
                partial = partial or tokens[j][1] == "partial"
                j -= 1
            restriction = text
            k = i + 1
            if k < len(tokens) and tokens[k][1] in _CLASS_KEYWORDS:  # operator record, ...
                restriction, k = tokens[k][1], k + 1
            if k < len(tokens) and tokens[k][0] == "ident" and tokens[k][1] != "extends":
                name = tokens[k][1]
                full = f"{stack[-1].name}.{name}" if stack else name
                short = k + 1 < len(tokens) and tokens[k + 1][1] == "="
                cls = ModelicaClass(full, restriction, partial, short, {}, line)
                classes.append(cls)
                if not short:
                    stack.append(cls)
                else:   # a short class ends at the first ';' outside parentheses
                    depth, m = 0, k + 2
                    while m < len(tokens) and not (depth == 0 and tokens[m][1] == ";"):
                        depth += {"(": 1, ")": -1}.get(tokens[m][1], 0)
                        cls.documented = cls.documented or tokens[m][1] == "Documentation"
                        m += 1
                    i = m
                    continue
                i = k + 1
                continue
        if kind == "ident" and text == "Documentation" and stack and i + 1 < len(tokens) \
                and tokens[i + 1][1] == "(":
            stack[-1].documented = True
        if kind == "ident" and text == "experiment" and stack and i + 1 < len(tokens) \
                and tokens[i + 1][1] == "(":
            k, depth = i + 2, 1
            while k < len(tokens) and depth:
                t = tokens[k][1]
                if t == "(":
                    depth += 1
                elif t == ")":
                    depth -= 1
                elif depth == 1 and tokens[k][0] == "ident" and tokens[k + 1][1] == "=":
                    value = tokens[k + 2][1]
                    sign = 1.0
                    if value in "+-":
                        sign, value = (-1.0 if value == "-" else 1.0), tokens[k + 3][1]
                    stack[-1].experiment[t] = sign * float(value)
                k += 1
            i = k
            continue
        i += 1
    if stack:
        raise ValueError(f"unterminated class {stack[-1].name}")
    return classes


def simulable_models(path: pathlib.Path | str = PACKAGE_FILE) -> list[ModelicaClass]:
    """Non-partial models and blocks."""
    return [c for c in list_classes(path) if c.restriction in ("model", "block") and not c.partial]


def examples(path: pathlib.Path | str = PACKAGE_FILE) -> list[ModelicaClass]:
    """The models of WormGear.Examples (each must carry an experiment annotation)."""
    return [c for c in simulable_models(path) if c.name.startswith("WormGear.Examples.")]


# ------------------------------------------------------------------ rumoca

def session():
    """A rumoca session that knows the package (loading any class of it makes it known)."""
    import rumoca
    sess = rumoca.Session()
    sess.load(str(PACKAGE_FILE), model="WormGear.Components.Fixed")
    return sess


def load(model: str, sess=None):
    """Compile one class of the package."""
    import rumoca
    sess = sess or rumoca.Session()
    return sess.load(str(PACKAGE_FILE), model=model)


def load_variant(base: str, modifiers: str = "", name: str = "Variant", sess=None,
                 equations: str = ""):
    """Compile `model <name> extends <base>(<modifiers>); end <name>;` next to the package."""
    sess = sess or session()
    mods = f"({modifiers})" if modifiers else ""
    src = f"model {name}\n  extends {base}{mods};\n{equations}end {name};\n"
    return sess.loads(src, model=name)


def load_source(source: str, name: str, sess=None):
    """Compile a model written in Modelica source that uses the package."""
    sess = sess or session()
    return sess.loads(source, model=name)


def sim_config(tolerance: float | None):
    import rumoca
    tol = tolerance if tolerance else 1e-8
    return rumoca.SimConfig(rtol=tol, atol=tol)


def simulate(model, experiment: dict, interval: float | None = None):
    """Simulate over the experiment interval; returns a dict of numpy arrays with 'time'."""
    import numpy as np
    start = experiment.get("StartTime", 0.0)
    stop = experiment["StopTime"]
    dt = interval or experiment.get("Interval") or (stop - start) / 500
    result = model.simulate(t=(start, stop), dt=dt, config=sim_config(experiment.get("Tolerance")))
    out = {"time": np.asarray(result.time, dtype=float)}
    for n in result.names:
        out[n] = np.asarray(result[n], dtype=float)
    return out


# ------------------------------------------------------------------ for the tests

_names = itertools.count(1)


def unique_name(prefix: str = "Variant") -> str:
    """A fresh top-level class name (a session keeps every class it was given)."""
    return f"{prefix}{next(_names)}"


@functools.lru_cache(maxsize=None)
def shared_session():
    return session()


def example_class(short_name: str) -> ModelicaClass:
    for c in examples():
        if c.name.rsplit(".", 1)[-1] == short_name:
            return c
    raise KeyError(short_name)


@functools.lru_cache(maxsize=None)
def example_run(short_name: str):
    """(model, result) of an example over its experiment, compiled and simulated once."""
    c = example_class(short_name)
    model = load(c.name)
    return model, simulate(model, c.experiment)


def run_variant(base: str, modifiers: str = "", experiment: dict | None = None, equations: str = ""):
    """(model, result) of `extends base(modifiers)`, over the base's experiment by default."""
    model = load_variant(base, modifiers, unique_name(), shared_session(), equations)
    if experiment is None:
        experiment = next(c for c in list_classes() if c.name == base).experiment
    return model, simulate(model, experiment)


def run_source(source_template: str, experiment: dict):
    """(model, result) of a model given as source; '{name}' in the template is its name."""
    name = unique_name("Source")
    model = load_source(source_template.format(name=name), name, shared_session())
    return model, simulate(model, experiment)


GEAR_SCALARS = ("ratio", "alpha", "lambda", "k", "eta_WG", "eta_GW", "p_th", "mu_WC", "mu_SC",
                "C_th", "T_start")
GEAR_ENUMS = ("threadType", "frictionModel", "frictionParameterization")
GEAR_TABLES = ("T_table", "eta_WG_table", "eta_GW_table")


def read_values(base: str, scalars: dict, arrays: dict | None = None, modifiers: str = "") -> dict:
    """Values of parameter expressions of a model, read back from a short simulation of
    `extends base(modifiers)` with one variable per expression (works for arrays and
    enumerations, which the compiler's parameter view does not report)."""
    arrays = arrays or {}
    lines = [f"  Real q_{key} = {expr};\n" for key, expr in scalars.items()]
    lines += [f"  Real q_{key}[size({expr}, 1)] = {expr};\n" for key, expr in arrays.items()]
    name = unique_name("Probe")
    mods = f"({modifiers})" if modifiers else ""
    src = f"model {name}\n  extends {base}{mods};\n{''.join(lines)}end {name};\n"
    model = load_source(src, name, shared_session())
    result = model.simulate(t=(0.0, 1e-6), dt=1e-6)
    out = {key: float(result[f"q_{key}"][0]) for key in scalars}
    for key in arrays:
        vals, i = [], 1
        while f"q_{key}[{i}]" in result:
            vals.append(float(result[f"q_{key}[{i}]"][0]))
            i += 1
        out[key] = tuple(vals)
    return out


def gear_parameters(base: str, prefix: str = "gear", modifiers: str = ""):
    """The oracle's GearParameters of the gear instance `prefix` of model `base`."""
    from wormgear import oracle
    scalars = {n: f"{prefix}.{n}" for n in GEAR_SCALARS}
    scalars.update({n: f"Integer({prefix}.{n})" for n in GEAR_ENUMS})
    scalars["nTable"] = f"{prefix}.nTable"
    values = read_values(base, scalars, {n: f"{prefix}.{n}" for n in GEAR_TABLES}, modifiers)
    n = int(values.pop("nTable"))
    kwargs = {("lambda_" if k == "lambda" else k): v for k, v in values.items()}
    for k in GEAR_ENUMS:
        kwargs[k] = int(kwargs[k])
    for k in GEAR_TABLES:
        kwargs[k] = tuple(kwargs[k][:n])
    return oracle.GearParameters(**kwargs)
