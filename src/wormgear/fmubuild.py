"""Build the WormGear FMUs from their declarations.

One TOML declaration per FMU (fmu/models/<Name>/model.toml, plus the shared files it
includes) is the single source of the FMU interface. From it this module generates both
modelDescription.xml and the C side (model_data.h/.c: the ModelData struct, the value
reference enum, the variable table, start values and state accessors), so names and
value references cannot drift apart. It then compiles one translation unit per FMU and
zips binary, sources and model description into <Name>.fmu.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import datetime
import functools
import html
import os
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

from . import __version__ as VERSION   # pyproject.toml's (wormgear/__init__.py reads it)
GENERATION_TOOL = f"WormGear fmubuild {VERSION}"

# The files the tool works from (FMU declarations and C sources, scenarios, WormGear.mo):
# the checkout when run from one, else the copy an installed wheel carries as package data
# (setup.py puts it there). FMUs are built into the checkout, or a per-user cache.
PACKAGE_DATA = Path(__file__).resolve().parent / "data"
_CHECKOUT = Path(__file__).resolve().parents[2]
INSTALLED = not ((_CHECKOUT / "fmu" / "models").is_dir() and (_CHECKOUT / "WormGear.mo").is_file())
REPO = PACKAGE_DATA if INSTALLED else _CHECKOUT
FMU_ROOT = REPO / "fmu"
MODELS_DIR = FMU_ROOT / "models"


def _user_cache() -> Path:
    if os.name == "nt":
        base = Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local")
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "wormgear" / VERSION


BUILD_ROOT = _user_cache() if INSTALLED else FMU_ROOT / "build"
DEFAULT_OUT = BUILD_ROOT / "fmus"
# The FMUs a wheel carries prebuilt (setup.py builds them), used where none has been built.
PACKAGED_FMUS = PACKAGE_DATA / "fmus"
# FMI 3.0 (2.5.1.1.1) names the entry point of documentation/licenses/ license.spdx,
# license.txt or license.html (ZIP names are case sensitive); FMI 2.0 the same folder
LICENSE_IN_FMU = "documentation/licenses/license.txt"
LICENSE_SPDX = "BSD-3-Clause"   # pyproject.toml's license (a test holds them equal)
MODEL_NAMES = ("SunPlanetWormGear", "WormDrive", "TorsenT1")

# Order of inclusion into the single translation unit all.c.
LAYER_SOURCES = ("wormgear_physics.c", "cosim_solver.c", "fmi2_layer.c")
HEADERS = ("model.h", "wormgear_physics.h")
# Parameters every FMU has for its FMI layer (fmu/models/, after the model's variables).
LAYER_PARAMETERS = "solver_parameters.toml"
LOG_CATEGORIES = (
    ("logEvents", "Log events"),
    ("logStatusWarning", "Log messages with status fmi2Warning"),
    ("logStatusDiscard", "Log messages with status fmi2Discard"),
    ("logStatusError", "Log messages with status fmi2Error"),
    ("logStatusFatal", "Log messages with status fmi2Fatal"),
    ("logFmiCalls", "Trace every FMI call and the values it sets (not enabled by loggingOn alone)"),
    ("logStatistics", "Co-Simulation: the work of every step (model evaluations, internal "
                      "steps, events), and the largest at termination (not enabled by loggingOn alone)"),
    ("logAll", "Log all messages"),
)

# SI base-unit exponents (kg, m, s, K, rad) and display units of every unit we use.
UNITS = {
    "rad": ({"rad": 1}, [("deg", 57.29577951308232)]),
    "rad/s": ({"rad": 1, "s": -1}, [("rpm", 9.549296585513721)]),
    "rad/s2": ({"rad": 1, "s": -2}, []),
    "N.m": ({"kg": 1, "m": 2, "s": -2}, []),
    "N.m.s/rad": ({"kg": 1, "m": 2, "s": -1, "rad": -1}, []),
    "W": ({"kg": 1, "m": 2, "s": -3}, []),
    "J": ({"kg": 1, "m": 2, "s": -2}, []),
    "K": ({"K": 1}, [("degC", 1.0, -273.15)]),
    "J/K": ({"kg": 1, "m": 2, "s": -2, "K": -1}, []),
    "kg.m2": ({"kg": 1, "m": 2}, []),
    "K/s": ({"K": 1, "s": -1}, []),
}
DERIVATIVE_UNIT = {"rad": "rad/s", "rad/s": "rad/s2", "K": "K/s", "J": "W"}

C_TYPE = {"Real": "double", "Integer": "int", "Boolean": "int", "Enumeration": "int"}
VT = {"Real": "VT_REAL", "Integer": "VT_INTEGER", "Boolean": "VT_BOOLEAN",
      "Enumeration": "VT_ENUMERATION"}
CAUSALITY = {"parameter": "CA_PARAMETER", "calculatedParameter": "CA_CALCULATED_PARAMETER",
             "input": "CA_INPUT", "output": "CA_OUTPUT", "local": "CA_LOCAL"}
VARIABILITY = {"constant": "VA_CONSTANT", "fixed": "VA_FIXED", "tunable": "VA_TUNABLE",
               "discrete": "VA_DISCRETE", "continuous": "VA_CONTINUOUS"}


class DeclarationError(ValueError):
    """A model declaration is inconsistent."""


@dataclasses.dataclass
class Enumeration:
    name: str            # e.g. WormGear.Types.ThreadType
    items: list          # [(literal, description)], values 1..n

    @property
    def short(self) -> str:
        return self.name.rsplit(".", 1)[-1]


@dataclasses.dataclass
class Scalar:
    """One FMI ScalarVariable."""
    name: str                  # FMI name, e.g. T_table[2] or der(T)
    field: str                 # C lvalue inside ModelData, e.g. T_table[1] or der_T
    base_type: str             # Real, Integer, Boolean, Enumeration
    declared_type: str | None  # enumeration type name
    causality: str
    variability: str
    start: float | int | None
    unit: str | None
    display_unit: str | None
    description: str
    nominal: float | None = None
    is_state: bool = False
    derivative_of: int | None = None   # 1-based index of the state (for der(x))
    event_indicator: bool = False
    reinit: bool = False       # a state that event updates may change (FMI: reinit="true")

    @property
    def initial(self) -> str | None:
        if self.causality in ("output", "local") and self.start is None:
            return "calculated"
        return None


@dataclasses.dataclass
class Declaration:
    name: str
    guid: str
    description: str
    stop_time: float
    step_size: float
    tolerance: float
    nz: int               # mode indicators (variables with event_indicator = true): the
                          # co-simulation solver locates their sign changes
    enumerations: dict
    scalars: list
    fields: list          # (c_type, field declarator, comment) of the ModelData struct
    states: list          # Scalar of each continuous state, in order
    derivatives: list     # matching der() Scalars
    # whether Model Exchange hosts get the mode indicators as event indicators; without them
    # the FMU switches modes by step events (fmi2CompletedIntegratorStep), see fmi2_layer.c
    declare_event_indicators: bool = True
    notes: str = ""       # what the FMU's documentation says of its physics ([model] notes)

    @property
    def nz_declared(self) -> int:
        return self.nz if self.declare_event_indicators else 0

    @property
    def real_inputs(self) -> list:
        return [s for s in self.scalars if s.causality == "input" and s.base_type == "Real"]

    @property
    def real_outputs(self) -> list:
        return [s for s in self.scalars if s.causality == "output" and s.base_type == "Real"]
    enumerations: dict
    scalars: list
    fields: list          # (c_type, field declarator, comment) of the ModelData struct
    states: list          # Scalar of each continuous state, in order

    @property
    def nx(self) -> int:
        return len(self.states)

    # the ModelStructure: [dependencies], unknown name -> [(known name, kind)], the states
    # and inputs an output or derivative may depend on; [initial_dependencies], state ->
    # what initializes it (filled by load_declaration)
    dependencies: dict = dataclasses.field(default_factory=dict)
    initial_dependencies: dict = dataclasses.field(default_factory=dict)


def _read_toml(path: Path) -> dict:
    with open(path, "rb") as f:
        return tomllib.load(f)


def load_declaration(name: str, models_dir: Path = MODELS_DIR) -> Declaration:
    """Read fmu/models/<name>/model.toml with its includes and expand it to scalars, with
    the dependencies of its ModelStructure."""
    d = _expand_declaration(name, models_dir)
    top = _read_toml(models_dir / name / "model.toml")
    d.dependencies, d.initial_dependencies = _read_dependencies(name, top, d.scalars)
    return d


def _expand_declaration(name: str, models_dir: Path = MODELS_DIR) -> Declaration:
    """The declaration's variables expanded to scalars, fields, states and derivatives."""
    path = models_dir / name / "model.toml"
    top = _read_toml(path)
    model = top["model"]
    raw_vars, raw_enums, internals = [], [], []
    for inc in model.get("include", []):
        part = _read_toml((path.parent / inc).resolve())
        raw_enums += part.get("enumeration", [])
        raw_vars += part.get("variable", [])
    raw_enums += top.get("enumeration", [])
    raw_vars += top.get("variable", [])
    # the co-simulation integrator's parameters, the FMI layer's own: last, so that they
    # leave the value references of the model's variables as they were
    raw_vars += _read_toml(models_dir / LAYER_PARAMETERS).get("variable", [])
    internals += top.get("internal", [])
    overrides = dict(top.get("start_overrides", {}))

    enums = {}
    for e in raw_enums:
        enums[e["name"]] = Enumeration(e["name"], [tuple(i) for i in e["items"]])

    names = set()
    scalars, fields, states = [], [], []
    for v in raw_vars:
        vname = v["name"]
        if vname in names:
            raise DeclarationError(f"{name}: variable {vname} declared twice")
        names.add(vname)
        causality = v.get("causality", "parameter")
        vtype = v["type"]
        declared = None
        if vtype in enums:
            declared, base = vtype, "Enumeration"
        elif vtype in C_TYPE:
            base = vtype
        else:
            raise DeclarationError(f"{name}: {vname} has unknown type {vtype}")
        if causality == "parameter":
            variability = v.get("variability", "fixed")
        else:
            variability = v.get("variability", "continuous" if base == "Real" else "discrete")
        start = overrides.pop(vname, v.get("start"))
        if causality == "input" and start is None:
            raise DeclarationError(f"{name}: input {vname} needs a start value")
        if causality == "parameter" and start is None:
            raise DeclarationError(f"{name}: parameter {vname} needs a start value")
        size = v.get("size")
        comment = v.get("description", "")
        if size is None:
            fields.append((C_TYPE[base], vname, comment))
            entries = [(vname, vname, start)]
        else:
            if not isinstance(start, list) or len(start) != size:
                raise DeclarationError(f"{name}: {vname} needs {size} start values")
            fields.append((C_TYPE[base], f"{vname}[{size}]", comment))
            entries = [(f"{vname}[{i + 1}]", f"{vname}[{i}]", start[i]) for i in range(size)]
        for fmi_name, field, st in entries:
            s = Scalar(fmi_name, field, base, declared, causality, variability, st,
                       v.get("unit") if v.get("unit") != "1" else None,
                       v.get("displayUnit"), comment, v.get("nominal"),
                       is_state=bool(v.get("state", False)),
                       event_indicator=bool(v.get("event_indicator", False)),
                       reinit=bool(v.get("reinit", False)))
            scalars.append(s)
            if s.is_state:
                if base != "Real" or size is not None:
                    raise DeclarationError(f"{name}: state {vname} must be a scalar Real")
                states.append(s)
    if overrides:
        raise DeclarationError(f"{name}: start_overrides for unknown {sorted(overrides)}")

    derivatives = []
    for s in states:
        state_index = scalars.index(s) + 1
        unit = DERIVATIVE_UNIT.get(s.unit)
        d = Scalar(f"der({s.name})", f"der_{s.field}", "Real", None, "local", "continuous",
                   None, unit, None, f"Time derivative of {s.name}", derivative_of=state_index)
        derivatives.append(d)
        fields.append(("double", f"der_{s.field}", f"der({s.name})"))
    scalars += derivatives
    for iv in internals:
        fields.append((C_TYPE[iv.get("type", "Real")], iv["name"], iv.get("description", "")))

    for s in scalars:
        if s.unit and s.unit not in UNITS:
            raise DeclarationError(f"{name}: {s.name} has unit {s.unit} with no definition")
    return Declaration(name, model["guid"], model.get("description", ""),
                       float(model.get("stop_time", 1.0)), float(model.get("step_size", 1e-3)),
                       float(model.get("tolerance", 1e-8)),
                       sum(1 for s in scalars if s.event_indicator),
                       enums, scalars, fields, states, derivatives,
                       bool(model.get("declare_event_indicators", True)),
                       model.get("notes", "").strip())


DEPENDENCY_KINDS = ("dependent", "constant", "fixed", "tunable", "discrete")


def _read_dependencies(name: str, top: dict, scalars: list) -> tuple[dict, dict]:
    """The [dependencies] and [initial_dependencies] tables of a declaration, checked:
    an entry "known" or "known:kind" names a state or input (kind: how the unknown depends
    on it, dependent unless given)."""
    by_name = {s.name: s for s in scalars}
    deps = {}
    for unknown, knowns in top.get("dependencies", {}).items():
        u = by_name.get(unknown)
        if u is None or not (u.causality == "output" or u.derivative_of is not None):
            raise DeclarationError(f"{name}: dependencies of {unknown}: not an output or derivative")
        entries = []
        for entry in knowns:
            known, _, kind = entry.partition(":")
            k = by_name.get(known)
            if k is None or not (k.is_state or k.causality == "input"):
                raise DeclarationError(f"{name}: {unknown} depends on {known}: not a state or input")
            if (kind or "dependent") not in DEPENDENCY_KINDS:
                raise DeclarationError(f"{name}: {unknown} depends on {known} as {kind}: the kind "
                                       f"must be one of {', '.join(DEPENDENCY_KINDS)}")
            entries.append((known, kind or "dependent"))
        deps[unknown] = entries
    initial = {}
    for state, knowns in top.get("initial_dependencies", {}).items():
        if state not in by_name or not by_name[state].is_state:
            raise DeclarationError(f"{name}: initial_dependencies of {state}: not a state")
        for known in knowns:
            if known not in by_name or by_name[known].causality not in ("parameter", "input"):
                raise DeclarationError(f"{name}: {state} starts from {known}: not a parameter or input")
        initial[state] = list(knowns)
    return deps, initial


def structure_dependencies(d: Declaration, unknown: Scalar, initial: bool = False):
    """[(known Scalar, kind)] of an unknown of the ModelStructure, or None (depends on all
    knowns) where the declaration lists none. At initialization (initial=True) the knowns
    are the inputs and parameters: a state depends on what initializes it, everything
    else on its inputs and, through the physics, on every parameter."""
    by_name = {s.name: s for s in d.scalars}
    if initial and unknown.is_state:
        if unknown.name not in d.initial_dependencies:
            return None
        return [(by_name[k], "dependent") for k in d.initial_dependencies[unknown.name]]
    if unknown.name not in d.dependencies:
        return None
    listed = [(by_name[k], kind) for k, kind in d.dependencies[unknown.name]]
    if not initial:
        return listed
    inputs = {id(k) for k, _ in listed if k.causality == "input"}
    return [(s, "dependent") for s in d.scalars
            if s.causality == "parameter" or id(s) in inputs]


def _dependency_attributes(deps, ref) -> str:
    """The dependencies and dependenciesKind attributes (ref: a known's index or value
    reference), or none where the unknown depends on all knowns."""
    if deps is None:
        return ""
    deps = sorted(deps, key=lambda dep: ref(dep[0]))   # FMI 2.0: in increasing order
    return (f' dependencies="{" ".join(str(ref(k)) for k, _ in deps)}"'
            f' dependenciesKind="{" ".join(kind for _, kind in deps)}"')


# --------------------------------------------------------------------------- XML

def provenance_attributes() -> str:
    """The copyright and license attributes of a model description (LICENSE's notice)."""
    notice = next(line for line in (REPO / "LICENSE").read_text().splitlines()
                  if line.startswith("Copyright"))
    return f" copyright={quoteattr(notice)} license=\"{LICENSE_SPDX}\""


def _fmt(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def unit_definitions_xml(d) -> list[str]:
    """The UnitDefinitions element of the units the FMU uses (the same in FMI 2.0 and 3.0)."""
    out = ["  <UnitDefinitions>"]
    for u in sorted({s.unit for s in d.scalars if s.unit}):
        base, displays = UNITS[u]
        attrs = " ".join(f'{k}="{v}"' for k, v in base.items())
        out.append(f'    <Unit name="{u}">')
        out.append(f"      <BaseUnit {attrs}/>")
        for disp in displays:
            offset = f' offset="{disp[2]!r}"' if len(disp) > 2 else ""
            out.append(f'      <DisplayUnit name="{disp[0]}" factor="{disp[1]!r}"{offset}/>')
        out.append("    </Unit>")
    out.append("  </UnitDefinitions>")
    return out


def _value_attributes(s, derivative) -> list[str]:
    """unit, displayUnit, nominal, derivative and start of one scalar, as XML attributes
    (the same in FMI 2.0 and 3.0 but for what `derivative` refers to)."""
    out = []
    if s.unit:
        out.append(f'unit="{s.unit}"')
    if s.display_unit:
        out.append(f'displayUnit="{s.display_unit}"')
    if s.nominal is not None:
        out.append(f'nominal="{s.nominal!r}"')
    if derivative is not None:
        out.append(f'derivative="{derivative}"')
    if s.reinit:
        out.append('reinit="true"')
    if s.start is not None:
        out.append(f'start="{_fmt(float(s.start) if s.base_type == "Real" else s.start)}"')
    return out


def model_description_xml(d: Declaration) -> str:
    now = datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0)
    out = ['<?xml version="1.0" encoding="UTF-8"?>']
    out.append(
        f'<fmiModelDescription fmiVersion="2.0" modelName="{d.name}" guid="{d.guid}"'
        f' description={quoteattr(d.description)} version="{VERSION}"{provenance_attributes()}'
        f' generationTool="{GENERATION_TOOL}" generationDateAndTime="{now.isoformat().replace("+00:00", "Z")}"'
        ' variableNamingConvention="structured"'
        f' numberOfEventIndicators="{d.nz_declared}">')
    common = ('canGetAndSetFMUstate="true" canSerializeFMUstate="true"'
              ' providesDirectionalDerivative="true"')
    sources = '<SourceFiles><File name="all.c"/></SourceFiles>'
    out.append(f'  <ModelExchange modelIdentifier="{d.name}" {common}>{sources}</ModelExchange>')
    out.append(f'  <CoSimulation modelIdentifier="{d.name}" {common}'
               ' canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false"'
               f' maxOutputDerivativeOrder="0">{sources}</CoSimulation>')
    out += unit_definitions_xml(d)
    out.append("  <TypeDefinitions>")
    for e in d.enumerations.values():
        out.append(f'    <SimpleType name="{e.name}">')
        out.append("      <Enumeration>")
        for i, (lit, desc) in enumerate(e.items, start=1):
            out.append(f'        <Item name="{lit}" value="{i}" description={quoteattr(desc)}/>')
        out.append("      </Enumeration>")
        out.append("    </SimpleType>")
    out.append("  </TypeDefinitions>")
    out.append("  <LogCategories>")
    for cat, desc in LOG_CATEGORIES:
        out.append(f'    <Category name="{cat}" description="{desc}"/>')
    out.append("  </LogCategories>")
    out.append(f'  <DefaultExperiment startTime="0.0" stopTime="{d.stop_time!r}"'
               f' tolerance="{d.tolerance!r}" stepSize="{d.step_size!r}"/>')
    out.append("  <ModelVariables>")
    for vr, s in enumerate(d.scalars):
        attrs = (f'name={quoteattr(s.name)} valueReference="{vr}" causality="{s.causality}"'
                 f' variability="{s.variability}"')
        if s.initial:
            attrs += f' initial="{s.initial}"'
        attrs += f" description={quoteattr(s.description)}"
        out.append(f"    <!-- index {vr + 1} -->")
        out.append(f"    <ScalarVariable {attrs}>")
        inner = []
        if s.declared_type:
            inner.append(f'declaredType="{s.declared_type}"')
        # FMI 2.0: derivative is the 1-based index of the state variable
        inner += _value_attributes(s, s.derivative_of)
        out.append(f"      <{s.base_type} {' '.join(inner)}/>")
        out.append("    </ScalarVariable>")
    out.append("  </ModelVariables>")
    out.append("  <ModelStructure>")
    idx = {id(s): i + 1 for i, s in enumerate(d.scalars)}
    outputs = [s for s in d.scalars if s.causality == "output"]
    out.append("    <Outputs>")
    ref2 = lambda k: idx[id(k)]  # noqa: E731 (FMI 2.0 refers to knowns by index)
    out += [f'      <Unknown index="{idx[id(s)]}"'
            f'{_dependency_attributes(structure_dependencies(d, s), ref2)}/>' for s in outputs]
    out.append("    </Outputs>")
    out.append("    <Derivatives>")
    out += [f'      <Unknown index="{idx[id(s)]}"'
            f'{_dependency_attributes(structure_dependencies(d, s), ref2)}/>' for s in d.derivatives]
    out.append("    </Derivatives>")
    initial = [s for s in d.scalars
               if (s.causality == "output" and s.initial == "calculated")
               or s.causality == "calculatedParameter"
               or (s.is_state and s.initial == "calculated") or s.derivative_of is not None]
    out.append("    <InitialUnknowns>")
    out += [f'      <Unknown index="{idx[id(s)]}"'
            f'{_dependency_attributes(structure_dependencies(d, s, initial=True), ref2)}/>'
            for s in initial]
    out.append("    </InitialUnknowns>")
    out.append("  </ModelStructure>")
    out.append("</fmiModelDescription>")
    return "\n".join(out) + "\n"


FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean",
             "Enumeration": "Enumeration"}


def time_value_reference(d: Declaration) -> int:
    """FMI 3.0 lists the independent variable: it gets the first free value reference."""
    return len(d.scalars)


def model_description_xml3(d: Declaration) -> str:
    """The FMI 3.0 model description of the same declaration: FMI 3 types (Float64, Int32,
    Boolean, Enumeration), the same value references, units and enumerations, the
    independent variable time, and event indicators as variables."""
    now = datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0)
    vr_of = {id(s): vr for vr, s in enumerate(d.scalars)}
    out = ['<?xml version="1.0" encoding="UTF-8"?>']
    out.append(
        f'<fmiModelDescription fmiVersion="3.0" modelName="{d.name}" instantiationToken="{d.guid}"'
        f' description={quoteattr(d.description)} version="{VERSION}"{provenance_attributes()}'
        f' generationTool="{GENERATION_TOOL}" generationDateAndTime="{now.isoformat().replace("+00:00", "Z")}"'
        ' variableNamingConvention="structured">')
    common = ('canGetAndSetFMUState="true" canSerializeFMUState="true"'
              ' providesDirectionalDerivatives="true" providesAdjointDerivatives="true"')
    out.append(f'  <ModelExchange modelIdentifier="{d.name}" {common}'
               ' needsCompletedIntegratorStep="true"/>')
    out.append(f'  <CoSimulation modelIdentifier="{d.name}" {common}'
               ' canHandleVariableCommunicationStepSize="true" hasEventMode="false"/>')
    out += unit_definitions_xml(d)
    out.append("  <TypeDefinitions>")
    for e in d.enumerations.values():
        out.append(f'    <EnumerationType name="{e.name}">')
        for i, (lit, desc) in enumerate(e.items, start=1):
            out.append(f'      <Item name="{lit}" value="{i}" description={quoteattr(desc)}/>')
        out.append("    </EnumerationType>")
    out.append("  </TypeDefinitions>")
    out.append("  <LogCategories>")
    for cat, desc in LOG_CATEGORIES:
        out.append(f'    <Category name="{cat}" description="{desc.replace("fmi2", "fmi3")}"/>')
    out.append("  </LogCategories>")
    out.append(f'  <DefaultExperiment startTime="0.0" stopTime="{d.stop_time!r}"'
               f' tolerance="{d.tolerance!r}" stepSize="{d.step_size!r}"/>')
    out.append("  <ModelVariables>")
    out.append(f'    <Float64 name="time" valueReference="{time_value_reference(d)}" '
               'causality="independent" variability="continuous" description="Simulation time"/>')
    for vr, s in enumerate(d.scalars):
        attrs = [f"name={quoteattr(s.name)}", f'valueReference="{vr}"']
        if s.declared_type:
            attrs.append(f'declaredType="{s.declared_type}"')
        attrs += [f'causality="{s.causality}"', f'variability="{s.variability}"']
        if s.initial:
            attrs.append(f'initial="{s.initial}"')
        attrs.append(f"description={quoteattr(s.description)}")
        # FMI 3.0: derivative is the value reference of the state variable
        attrs += _value_attributes(s, None if s.derivative_of is None
                                   else vr_of[id(d.scalars[s.derivative_of - 1])])
        out.append(f"    <{FMI3_TYPE[s.base_type]} {' '.join(attrs)}/>")
    out.append("  </ModelVariables>")
    out.append("  <ModelStructure>")
    ref3 = lambda k: vr_of[id(k)]  # noqa: E731 (FMI 3.0 refers to knowns by value reference)
    for s in d.scalars:
        if s.causality == "output":
            out.append(f'    <Output valueReference="{vr_of[id(s)]}"'
                       f'{_dependency_attributes(structure_dependencies(d, s), ref3)}/>')
    for s in d.derivatives:
        out.append(f'    <ContinuousStateDerivative valueReference="{vr_of[id(s)]}"'
                   f'{_dependency_attributes(structure_dependencies(d, s), ref3)}/>')
    for s in d.scalars:
        if ((s.causality == "output" and s.initial == "calculated")
                or s.causality == "calculatedParameter" or s.derivative_of is not None):
            deps = structure_dependencies(d, s, initial=True)
            out.append(f'    <InitialUnknown valueReference="{vr_of[id(s)]}"'
                       f'{_dependency_attributes(deps, ref3)}/>')
    for s in d.scalars:
        if s.event_indicator and d.declare_event_indicators:
            out.append(f'    <EventIndicator valueReference="{vr_of[id(s)]}"/>')
    out.append("  </ModelStructure>")
    out.append("</fmiModelDescription>")
    return "\n".join(out) + "\n"


def build_description_xml3(d: Declaration) -> str:
    """sources/buildDescription.xml of an FMI 3.0 source FMU: one translation unit."""
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<fmiBuildDescription fmiVersion="3.0">\n'
            f'  <BuildConfiguration modelIdentifier="{d.name}">\n'
            '    <SourceFileSet language="C99">\n      <SourceFile name="all3.c"/>\n'
            '    </SourceFileSet>\n  </BuildConfiguration>\n</fmiBuildDescription>\n')


# --------------------------------------------------------------------------- C side

def _c_ident(s: Scalar) -> str:
    return "vr_" + s.field.replace("[", "_").replace("]", "").replace("(", "_").replace(")", "")


def _c_literal(value, base: str) -> str:
    if base == "Real":
        return repr(float(value))
    if base == "Boolean":
        return "1" if value else "0"
    return str(int(value))


def model_data_h(d: Declaration) -> str:
    out = [f"/* Generated from fmu/models/{d.name}/model.toml by wormgear.fmubuild: do not edit. */",
           "#ifndef WORMGEAR_MODEL_DATA_H", "#define WORMGEAR_MODEL_DATA_H", "",
           f'#define MODEL_IDENTIFIER_STRING "{d.name}"',
           f'#define INSTANTIATION_TOKEN "{d.guid}"',
           f"#define NX {d.nx}",
           f"#define NZ {d.nz}",
           f"#define NZ_DECLARED {d.nz_declared}",
           f"#define N_REAL_INPUTS {len(d.real_inputs)}",
           f"#define N_REAL_OUTPUTS {len(d.real_outputs)}",
           f"#define N_VARIABLES {len(d.scalars)}", ""]
    for e in d.enumerations.values():
        lits = ", ".join(f"{e.short}_{lit} = {i}" for i, (lit, _) in enumerate(e.items, start=1))
        out.append(f"enum {{ {lits} }};  /* {e.name} */")
    out += ["", "typedef struct {"]
    for ctype, decl, comment in d.fields:
        out.append(f"    {ctype} {decl};  /* {comment} */".replace("*/ */", "*/"))
    out += ["} ModelData;", "", "enum ValueReference {"]
    out += [f"    {_c_ident(s)} = {vr}," for vr, s in enumerate(d.scalars)]
    out += ["};", "", "#endif", ""]
    return "\n".join(out)


def model_data_c(d: Declaration) -> str:
    out = [f"/* Generated from fmu/models/{d.name}/model.toml by wormgear.fmubuild: do not edit. */",
           "#include <string.h>", '#include "model.h"', "",
           "const VariableInfo MODEL_VARIABLES[N_VARIABLES] = {"]
    for vr, s in enumerate(d.scalars):
        field = s.field
        if "[" in field:
            base, index = field[:-1].split("[")
            offset = f"offsetof(ModelData, {base}) + {index} * sizeof(double)"
        else:
            offset = f"offsetof(ModelData, {field})"
        out.append(f'    {{"{s.name}", {vr}, {VT[s.base_type]}, {CAUSALITY[s.causality]}, '
                   f"{VARIABILITY[s.variability]}, {offset}, {int(s.is_state)}, "
                   f"{int(s.derivative_of is not None)}}},")
    out += ["};", "", "const size_t MODEL_REAL_INPUTS[N_REAL_INPUTS > 0 ? N_REAL_INPUTS : 1] = {"]
    out += [f"    offsetof(ModelData, {s.field})," for s in d.real_inputs] or ["    0"]
    out += ["};", "", "const size_t MODEL_REAL_OUTPUTS[N_REAL_OUTPUTS > 0 ? N_REAL_OUTPUTS : 1] = {"]
    out += [f"    offsetof(ModelData, {s.field})," for s in d.real_outputs] or ["    0"]
    out += ["};", "", "void model_set_start_values(ModelData *m)", "{",
            "    memset(m, 0, sizeof(*m));"]
    for s in d.scalars:
        if s.start is not None:
            out.append(f"    m->{s.field} = {_c_literal(s.start, s.base_type)};")
    out += ["}", ""]
    out += ["void model_get_states(const ModelData *m, double x[])", "{"]
    out += [f"    x[{i}] = m->{s.field};" for i, s in enumerate(d.states)]
    out += ["}", "", "void model_set_states(ModelData *m, const double x[])", "{"]
    out += [f"    m->{s.field} = x[{i}];" for i, s in enumerate(d.states)]
    out += ["}", "", "void model_get_nominals(const ModelData *m, double nominal[])", "{",
            "    (void)m;"]
    out += [f"    nominal[{i}] = {float(s.nominal or 1.0)!r};" for i, s in enumerate(d.states)]
    out += ["}", "", "void model_get_derivatives(const ModelData *m, double dx[])", "{"]
    out += [f"    dx[{i}] = m->der_{s.field};" for i, s in enumerate(d.states)]
    out += ["}", ""]
    return "\n".join(out)


def all_c(d: Declaration) -> str:
    lines = [f"/* {d.name}: the whole FMU as one translation unit, so that any host can"
             " compile it with no defines. */", '#include "model_data.c"', '#include "model.c"']
    lines += [f'#include "{src}"' for src in LAYER_SOURCES]
    return "\n".join(lines) + "\n"


def fmi2_function_names() -> list[str]:
    """Every function fmi2Functions.h declares."""
    import re
    text = (fmi_headers_dir() / "fmi2Functions.h").read_text()
    return re.findall(r"^#define (fmi2\w+)\s+fmi2FullName", text, re.M)


def all3_c(d: Declaration) -> str:
    """The FMI 3.0 translation unit: the same model, physics and solver; the FMI 2.0 layer
    with its functions renamed wg2_fmi2... (not exported: they are the FMI 3.0 layer's
    engine, not this FMU's interface)."""
    lines = [f"/* {d.name} as an FMI 3.0 FMU: one translation unit, compiled with no defines. */",
             '#include "model_data.c"', '#include "model.c"']
    lines += [f'#include "{src}"' for src in LAYER_SOURCES if src != "fmi2_layer.c"]
    lines.append('#include "fmi2Functions.h"')
    for name in fmi2_function_names():
        lines += [f"#undef {name}", f"#define {name} wg2_{name}"]
    lines += ['#include "fmi2_layer.c"', '#include "fmi3_layer.c"']
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- build

def fmi_headers_dir() -> Path:
    """The FMI 2.0 and 3.0 headers the build compiles against, an importer's: those fmpy
    ships (fmpy's version is pinned, so they are too)."""
    import fmpy
    return Path(fmpy.__file__).parent / "c-code"


def platform_dir() -> str:
    """The binaries/ folder of this machine's own build."""
    import platform as _platform
    import fmpy  # fmpy knows the FMI 2.0 platform folder name (linux64, win64, darwin64)
    if sys.platform.startswith("linux") and _platform.machine().lower() in ("aarch64", "arm64"):
        return "aarch64-linux"   # FMI 2.0 has no name of its own for it: the FMI 3.0 tuple
    return fmpy.platform


def shared_library_suffix() -> str:
    return {"win32": ".dll", "darwin": ".dylib"}.get(sys.platform, ".so")


@dataclasses.dataclass(frozen=True)
class Platform:
    """A binaries/ folder the build can fill, and the compiler that fills it."""
    folder: str
    compiler: str        # executable name; "" for this machine's own compiler ($CC or cc)
    suffix: str
    flags: tuple = ()

    @property
    def folder3(self) -> str:
        """The FMI 3.0 platform tuple of the same binaries."""
        return FMI3_FOLDERS.get(self.folder, self.folder)

    def cc(self) -> str:
        return self.compiler or os.environ.get("CC", "cc")

    def installed(self) -> bool:
        return shutil.which(self.cc()) is not None

    def available(self) -> bool:
        """The compiler is installed and builds a shared library with the C library headers
        (a cross compiler may lack them: Debian's recommends libc6-dev-arm64-cross)."""
        return self.installed() and _compiler_works(self.cc(), self.suffix, self.flags)


@functools.lru_cache(maxsize=None)
def _compiler_works(cc: str, suffix: str, flags: tuple) -> bool:
    with tempfile.TemporaryDirectory(prefix="wormgear-cc-") as tmp:
        src = Path(tmp) / "probe.c"
        src.write_text("#include <math.h>\n#include <stdlib.h>\n#include <string.h>\n"
                       "double probe(double x) { return sqrt(x) + (double)strlen(\"x\"); }\n")
        cmd = [cc, "-std=c99", "-shared", *flags, str(src), "-o", str(Path(tmp) / f"probe{suffix}"), "-lm"]
        try:
            return subprocess.run(cmd, capture_output=True, timeout=120).returncode == 0
        except (OSError, subprocess.TimeoutExpired):
            return False


# linux64 and win64 are FMI 2.0 platform names; for 64-bit ARM Linux, which FMI 2.0 does
# not name, the folder is the FMI 3.0 platform tuple aarch64-linux (FMI 2.0.4 lets FMUs use
# the FMI 3.0 names for platforms it does not list; Reference-FMUs do the same).
FMI3_FOLDERS = {"linux64": "x86_64-linux", "win64": "x86_64-windows", "darwin64": "x86_64-darwin",
                "aarch64-linux": "aarch64-linux"}
CROSS_PLATFORMS = (
    Platform("win64", "x86_64-w64-mingw32-gcc", ".dll", ("-s", "-static-libgcc")),
    Platform("aarch64-linux", "aarch64-linux-gnu-gcc", ".so", ("-fPIC", "-fvisibility=hidden", "-s")),
)


def native_platform() -> Platform:
    flags = ("-fPIC", "-fvisibility=hidden") if not sys.platform.startswith("win") else ()
    return Platform(platform_dir(), "", shared_library_suffix(), flags)


def platforms(names=None) -> list:
    """The platforms to build: this machine's own and, unless names are given, every cross
    platform whose compiler is installed. An unknown or unavailable name is an error."""
    native = native_platform()
    known = {native.folder: native, **{p.folder: p for p in CROSS_PLATFORMS}}
    if names is None:
        return [native] + [p for p in CROSS_PLATFORMS if p.folder != native.folder and p.available()]
    out = []
    for n in names:
        if n not in known:
            raise DeclarationError(f"unknown platform {n!r}: choose from {', '.join(known)}")
        if not known[n].installed():
            raise DeclarationError(f"platform {n}: the compiler {known[n].cc()} is not installed "
                                   f"(e.g. apt-get install {'gcc-mingw-w64-x86-64' if n == 'win64' else 'gcc-aarch64-linux-gnu'})")
        if not known[n].available():
            raise DeclarationError(f"platform {n}: the compiler {known[n].cc()} cannot build a shared "
                                   f"library with the C library headers (e.g. apt-get install "
                                   f"{'mingw-w64-x86-64-dev' if n == 'win64' else 'libc6-dev-arm64-cross'})")
        out.append(known[n])
    return out


VARIANT_FLAGS = {
    "release": ["-O2"],
    "debug": ["-O0", "-g"],
    # float-cast-overflow is not part of gcc's -fsanitize=undefined: asked for explicitly.
    "sanitize": ["-O1", "-g", "-fno-omit-frame-pointer",
                 "-fsanitize=address,undefined,float-cast-overflow",
                 "-fno-sanitize-recover=all"],
}


def write_sources(d: Declaration, src_dir: Path) -> None:
    """Everything needed to rebuild the FMU: generated, model, physics, layer, headers."""
    src_dir.mkdir(parents=True, exist_ok=True)
    (src_dir / "model_data.h").write_text(model_data_h(d))
    (src_dir / "model_data.c").write_text(model_data_c(d))
    (src_dir / "all.c").write_text(all_c(d))
    shutil.copy(MODELS_DIR / d.name / "model.c", src_dir / "model.c")
    for h in HEADERS:
        shutil.copy(FMU_ROOT / "include" / h, src_dir / h)
    for c in LAYER_SOURCES:
        shutil.copy(FMU_ROOT / "src" / c, src_dir / c)
    for extra in sorted((FMU_ROOT / "src").glob("*.h")):
        shutil.copy(extra, src_dir / extra.name)
    # the standard's headers are not part of the FMU: the importer supplies them (FMI 3.0
    # 2.5.1.3; FMI 2.0 the same in practice), so that they never shadow the importer's own


def write_sources3(d: Declaration, src_dir: Path) -> None:
    """The FMI 3.0 FMU's sources: those of the FMI 2.0 one plus its layer and headers."""
    write_sources(d, src_dir)
    (src_dir / "all3.c").write_text(all3_c(d))
    (src_dir / "buildDescription.xml").write_text(build_description_xml3(d))
    shutil.copy(FMU_ROOT / "src" / "fmi3_layer.c", src_dir / "fmi3_layer.c")


def compile_binary(src_dir: Path, output: Path, variant: str = "release",
                   cc: str | None = None, platform: Platform | None = None,
                   unit: str = "all.c") -> None:
    """One shared library from one translation unit (all.c: FMI 2.0, all3.c: FMI 3.0)."""
    platform = platform or native_platform()
    cc = cc or platform.cc()
    output.parent.mkdir(parents=True, exist_ok=True)
    cmd = [cc, "-std=c99", "-shared", *platform.flags,
           "-Wall", "-Wextra", "-Wpedantic", "-Werror", *VARIANT_FLAGS[variant],
           "-I", str(src_dir), "-I", str(fmi_headers_dir()), str(src_dir / unit), "-o", str(output), "-lm"]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        raise RuntimeError(f"compiling {src_dir.parent.name} failed:\n{' '.join(cmd)}\n"
                           f"{result.stdout}{result.stderr}")


@dataclasses.dataclass
class BuildResult:
    name: str
    path: Path
    size: int
    seconds: float


def _zip(work: Path, fmu_path: Path) -> None:
    fmu_path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(fmu_path, "w", zipfile.ZIP_DEFLATED) as z:
        for f in sorted(work.rglob("*")):
            if f.is_file():
                z.write(f, f.relative_to(work).as_posix())


def documentation_html(d: Declaration) -> str:
    """The FMU's documentation/index.html: what it is and how its co-simulation integrator
    is set (docs/realtime.md in more words)."""
    notes = "".join(f"<p>{html.escape(p.strip())}</p>" for p in d.notes.split("\n\n") if p.strip())
    return (f"<html><body><h1>{d.name}</h1><p>{d.description}</p>{notes}"
            "<h2>Co-Simulation integrator</h2><ul>"
            "<li>Error-controlled and adaptive (parameter <code>fixedSteps</code> = 0, the "
            "default). Its tolerance is the host's: <code>fmi2SetupExperiment</code> or "
            "<code>fmi3EnterInitializationMode</code> with <code>toleranceDefined</code>; "
            f"without one it is {d.tolerance!r}, as the DefaultExperiment declares. Allowed: "
            "0 &lt;= tolerance &lt; 1 (below 1e-14 it is raised to 1e-14).</li>"
            "<li>Real time: <code>fixedSteps</code> = N (1..10000) takes N fixed steps of an "
            "L-stable implicit method per communication step, at most 10*N + 2 model "
            "evaluations and no heap allocation per step.</li>"
            "<li>The log category <code>logStatistics</code> reports the work of every step "
            "and the largest at termination.</li></ul>"
            "<p>See WormGear's README and docs/ (fmu-variables.md, realtime.md, "
            "fmi-hosts.md) for variables, units and examples.</p></body></html>\n")


def build_fmu(name: str, out_dir: Path = DEFAULT_OUT, variant: str = "release",
              work_root: Path | None = None, targets: list | None = None,
              out_dir3: Path | None = None) -> BuildResult:
    """One FMU with a binary for each target platform (default: this machine's own and
    every cross platform whose compiler is installed; sanitized builds: this machine's).
    With out_dir3, the FMI 3.0 FMU of the same declaration and sources goes there too."""
    t0 = time.perf_counter()
    d = load_declaration(name)
    root = work_root or out_dir.parent / f"work-{variant}"
    work = root / name
    if work.exists():
        shutil.rmtree(work)
    (work / "documentation").mkdir(parents=True)
    write_sources(d, work / "sources")
    (work / "modelDescription.xml").write_text(model_description_xml(d))
    if targets is None:
        targets = platforms() if variant == "release" else [native_platform()]
    jobs = [(work / "sources", work / "binaries" / t.folder / (name + t.suffix), t, "all.c")
            for t in targets]
    work3 = root / f"{name}-fmi3"
    if out_dir3 is not None:
        if work3.exists():
            shutil.rmtree(work3)
        write_sources3(d, work3 / "sources")
        (work3 / "modelDescription.xml").write_text(model_description_xml3(d))
        jobs += [(work3 / "sources", work3 / "binaries" / t.folder3 / (name + t.suffix), t, "all3.c")
                 for t in targets]
    # the compilers run side by side (each is one process on one translation unit)
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        for f in [pool.submit(compile_binary, src, out, variant, platform=t, unit=unit)
                  for src, out, t, unit in jobs]:
            f.result()
    (work / "documentation" / "index.html").write_text(documentation_html(d))
    (work / LICENSE_IN_FMU).parent.mkdir()
    shutil.copy(REPO / "LICENSE", work / LICENSE_IN_FMU)
    fmu_path = out_dir / f"{name}.fmu"
    _zip(work, fmu_path)
    if out_dir3 is not None:
        shutil.copytree(work / "documentation", work3 / "documentation")
        _zip(work3, out_dir3 / f"{name}.fmu")
    return BuildResult(name, fmu_path, fmu_path.stat().st_size, time.perf_counter() - t0)


def fmi3_dir(out_dir: Path) -> Path:
    """Where the FMI 3.0 set of a build goes: beside the FMI 2.0 one (fmus -> fmus3)."""
    return out_dir.parent / (out_dir.name + "3")


def build_all(out_dir: Path = DEFAULT_OUT, variant: str = "release",
              names=MODEL_NAMES, targets: list | None = None,
              fmi3: bool = True) -> list[BuildResult]:
    """Every FMU as FMI 2.0 into out_dir and, with fmi3, as FMI 3.0 into fmi3_dir(out_dir)."""
    out3 = fmi3_dir(out_dir) if fmi3 else None
    return [build_fmu(n, out_dir, variant, targets=targets, out_dir3=out3) for n in names]


def openmodelica_script(names, out_dir: Path) -> str:
    mo = (REPO / "WormGear.mo").as_posix()
    lines = [f'cd("{out_dir.as_posix()}");', f'if not loadFile("{mo}") then',
             '  print(getErrorString()); exit(1);', "end if;"]
    for n in names:
        lines += [f'r := buildModelFMU(WormGear.FMU.{n}, version="2.0", fmuType="me_cs",'
                  f' fileNamePrefix="{n}");',
                  'if r == "" then print(getErrorString()); exit(1); end if;']
    return "\n".join(lines) + "\n"


def build_with_openmodelica(out_dir: Path, names=MODEL_NAMES) -> list[BuildResult]:
    omc = os.environ.get("WORMGEAR_OMC") or shutil.which("omc")
    if omc is None:
        raise RuntimeError("OpenModelica's compiler 'omc' is not on PATH (nor named by "
                           "WORMGEAR_OMC): install OpenModelica (it is not available from this "
                           "project's package sources) or use the native build (--tool native).")
    out_dir.mkdir(parents=True, exist_ok=True)
    script = out_dir / "export_fmus.mos"
    script.write_text(openmodelica_script(names, out_dir))
    t0 = time.perf_counter()
    # the new frontend: the old one of omc 1.17 and earlier mis-types valid models
    result = subprocess.run([omc, "-d=newInst", str(script)], capture_output=True, text=True,
                            cwd=out_dir)
    if result.returncode != 0 or "error" in result.stdout.lower():
        raise RuntimeError(f"omc failed:\n{result.stdout}{result.stderr}")
    seconds = (time.perf_counter() - t0) / max(len(names), 1)
    return [BuildResult(n, out_dir / f"{n}.fmu", (out_dir / f"{n}.fmu").stat().st_size, seconds)
            for n in names]
