"""Scenarios: one FMU, its parameters, its inputs and a time span, run through fmpy.

A scenario is a small TOML (or JSON) file; the named ones live in the repository's
`scenarios/` folder. The format, by example:

    name = "my-study"
    description = "What this run shows"
    fmu = "TorsenT1"            # SunPlanetWormGear, WormDrive, TorsenT1 or a path to an .fmu
    stop_time = 5.0             # [s]
    step = 0.01                 # communication step and output interval [s]

    [parameters]                # FMU parameters; numbers in SI units unless a unit is given
    frictionModel = "TemperatureDependentEfficiency"   # enumerations by name or number
    T_table = [273.15, 323.15, 373.15]                 # arrays fill T_table[1..n] and nTable
    lambda = "12 deg"                                  # display units of the FMU: deg, rpm, degC

    [inputs]                    # FMU inputs: constants or time tables (linear in between,
    tau_left = -60.0            # held after the last point; repeat a time for a step)
    tau_case = { time = [0.0, 0.5], value = [0.0, 500.0] }

Everything the user can get wrong is checked here, before the FMU is touched, and
reported as a UserError that names the problem and the fix. What only the FMU can judge
(parameter ranges) comes back as the FMU's own fmi2Error log message.
"""
from __future__ import annotations

import atexit
import dataclasses
import difflib
import hashlib
import json
import math
import re
import shutil
import tempfile
import textwrap
import tomllib
from pathlib import Path

import numpy as np

from . import fmubuild
from .errors import UserError

SCENARIO_DIR = fmubuild.REPO / "scenarios"
FMI_TYPES = ("CoSimulation", "ModelExchange")
TABLE_PARAMETERS = ("T_table", "eta_WG_table", "eta_GW_table")


# --------------------------------------------------------------------------- scenario

@dataclasses.dataclass
class Scenario:
    name: str
    fmu: str
    stop_time: float
    step: float
    description: str = ""
    parameters: dict = dataclasses.field(default_factory=dict)
    inputs: dict = dataclasses.field(default_factory=dict)
    outputs: list | None = None
    fmi_type: str = "CoSimulation"
    sweep: dict | None = None
    rtol: float | None = None   # Model Exchange: the integrator's relative tolerance
    inputs_file: str | None = None  # CSV of input signals, relative to the scenario file
    source: str | None = None

    @classmethod
    def from_dict(cls, d: dict, source: str | None = None) -> "Scenario":
        where = f"scenario {source}" if source else "scenario"
        known = {f.name for f in dataclasses.fields(cls)} - {"source"}
        unknown = sorted(set(d) - known)
        if unknown:
            raise UserError(f"{where}: unknown key(s) {', '.join(unknown)}; "
                            f"allowed: {', '.join(sorted(known))}")
        for key in ("fmu", "stop_time"):
            if key not in d:
                raise UserError(f"{where}: '{key}' is missing (e.g. fmu = \"TorsenT1\", "
                                "stop_time = 1.0)")
        try:
            stop_time = float(d["stop_time"])
            step = float(d.get("step", stop_time / 500.0))
        except (TypeError, ValueError):
            raise UserError(f"{where}: stop_time and step must be numbers [s]") from None
        if not (stop_time > 0 and step > 0 and step <= stop_time):
            raise UserError(f"{where}: need 0 < step <= stop_time (got step={step}, "
                            f"stop_time={stop_time})")
        fmi_type = d.get("fmi_type", "CoSimulation")
        if fmi_type not in FMI_TYPES:
            raise UserError(f"{where}: fmi_type must be one of {', '.join(FMI_TYPES)}")
        for key in ("parameters", "inputs", "sweep"):
            if key in d and not isinstance(d[key], dict):
                raise UserError(f"{where}: [{key}] must be a table of name = value")
        outputs = d.get("outputs")
        if outputs is not None and not (isinstance(outputs, list)
                                        and all(isinstance(o, str) for o in outputs)):
            raise UserError(f"{where}: outputs must be a list of variable names")
        rtol = d.get("rtol")
        if rtol is not None and not (isinstance(rtol, (int, float)) and 0 < rtol < 1):
            raise UserError(f"{where}: rtol must be a relative tolerance in (0, 1), e.g. 1e-8")
        return cls(name=str(d.get("name") or Path(source or "scenario").stem), fmu=str(d["fmu"]),
                   stop_time=stop_time, step=step, description=str(d.get("description", "")),
                   parameters=dict(d.get("parameters", {})), inputs=dict(d.get("inputs", {})),
                   outputs=outputs, fmi_type=fmi_type, sweep=d.get("sweep"), rtol=rtol,
                   inputs_file=d.get("inputs_file"), source=source)

    def replace(self, **changes) -> "Scenario":
        return dataclasses.replace(self, **changes)


def list_scenarios(directory: Path = SCENARIO_DIR) -> list[Scenario]:
    """The named scenarios, sorted by name."""
    if not directory.is_dir():
        return []
    return sorted((read_scenario_file(p) for p in directory.glob("*.toml")), key=lambda s: s.name)


def read_scenario_file(path: Path) -> Scenario:
    path = Path(path)
    try:
        if path.suffix.lower() == ".json":
            data = json.loads(path.read_text())
        else:
            with open(path, "rb") as f:
                data = tomllib.load(f)
    except FileNotFoundError:
        raise UserError(f"scenario file {path} does not exist") from None
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as e:
        raise UserError(f"scenario file {path} is not valid "
                        f"{'JSON' if path.suffix.lower() == '.json' else 'TOML'}: {e}") from None
    if not isinstance(data, dict):
        raise UserError(f"scenario file {path} must hold a table (name = value pairs)")
    return Scenario.from_dict(data, source=str(path))


def load_scenario(ref: str, directory: Path = SCENARIO_DIR) -> Scenario:
    """A named scenario (e.g. torsen-split-traction) or a .toml/.json file."""
    path = Path(ref)
    if path.suffix.lower() in (".toml", ".json") or path.exists():
        return read_scenario_file(path)
    named = {s.name: s for s in list_scenarios(directory)}
    if ref in named:
        return named[ref]
    hint = difflib.get_close_matches(ref, named, n=1)
    raise UserError(f"unknown scenario '{ref}'"
                    + (f": did you mean '{hint[0]}'?" if hint else "")
                    + f" Named scenarios: {', '.join(named) or '(none)'}; "
                    "list them with `wormgear simulate --list`, or give a .toml/.json file.")


# --------------------------------------------------------------------------- FMUs

def resolve_fmu(fmu: str, fmu_dir: Path | None = None) -> Path:
    """Path of the FMU a scenario names: a file, or a model name looked up in fmu_dir if
    given, else in the build folder (the checkout's fmu/build, or the user's cache when
    installed) and then among the FMUs the wheel carries prebuilt."""
    if fmu.lower().endswith(".fmu") or "/" in fmu:
        path = Path(fmu)
        if not path.exists():
            raise UserError(f"FMU file {path} does not exist")
        return path
    folders = [Path(fmu_dir)] if fmu_dir else [fmubuild.DEFAULT_OUT, fmubuild.PACKAGED_FMUS]
    for folder in folders:
        if (folder / f"{fmu}.fmu").exists():
            return folder / f"{fmu}.fmu"
    path = folders[0] / f"{fmu}.fmu"
    if fmu not in fmubuild.MODEL_NAMES:
        hint = difflib.get_close_matches(fmu, fmubuild.MODEL_NAMES, n=1)
        raise UserError(f"unknown FMU '{fmu}'" + (f": did you mean '{hint[0]}'?" if hint else "")
                        + f" WormGear's FMUs are {', '.join(fmubuild.MODEL_NAMES)}.")
    raise UserError(f"{path} is missing: build the FMUs first with `wormgear build` "
                    f"(or `make fmus`), or point --fmu-dir at a folder holding {fmu}.fmu")


_EXTRACTED: dict = {}


def _cleanup_extracted() -> None:
    for model in _EXTRACTED.values():
        shutil.rmtree(model.unzipdir, ignore_errors=True)
    _EXTRACTED.clear()


atexit.register(_cleanup_extracted)


class FmuModel:
    """An FMU unzipped once, with its model description and the name lookups we need."""

    def __init__(self, blob: bytes, label: str):
        from fmpy import extract, read_model_description
        self.label = label
        self.unzipdir = tempfile.mkdtemp(prefix="wormgear-fmu-")
        fmu_file = Path(self.unzipdir) / "model.fmu"
        fmu_file.write_bytes(blob)
        try:
            self.md = read_model_description(str(fmu_file), validate=False)
            extract(str(fmu_file), self.unzipdir)
        except Exception as e:
            raise UserError(f"{label} is not a readable FMU ({e}): rebuild it with "
                            "`wormgear build`") from None
        fmu_file.unlink()
        self.name = self.md.modelName
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.units = {u.name: u for u in self.md.unitDefinitions}

    @classmethod
    def from_declaration(cls, name: str) -> "FmuModel":
        """The model description of a WormGear FMU from its declaration in fmu/models, with
        nothing compiled: enough for everything but a simulation (closed forms, checks)."""
        import io
        import zipfile
        key = f"declaration:{name}"
        if key not in _EXTRACTED:
            blob = io.BytesIO()
            with zipfile.ZipFile(blob, "w") as z:
                z.writestr("modelDescription.xml",
                           fmubuild.model_description_xml(fmubuild.load_declaration(name)))
            _EXTRACTED[key] = cls(blob.getvalue(), f"the {name} declaration")
        return _EXTRACTED[key]

    @classmethod
    def open(cls, path) -> "FmuModel":
        path = Path(path)
        return cls.from_bytes(path.read_bytes(), path.name)

    @classmethod
    def from_bytes(cls, blob: bytes, label: str = "FMU") -> "FmuModel":
        key = hashlib.sha256(blob).hexdigest()
        if key not in _EXTRACTED:
            _EXTRACTED[key] = cls(blob, label)
        return _EXTRACTED[key]

    # names by causality
    def names(self, causality: str) -> list[str]:
        return [v.name for v in self.md.modelVariables if v.causality == causality]

    @property
    def parameters(self) -> list[str]:
        return self.names("parameter")

    @property
    def inputs(self) -> list[str]:
        return self.names("input")

    @property
    def outputs(self) -> list[str]:
        return self.names("output")

    def default(self, name: str):
        v = self.variables[name]
        if v.type in ("Real", "Float64"):     # FMI 2.0, FMI 3.0
            return float(v.start)
        if v.type == "Boolean":
            return v.start in (True, "true", "1", 1)
        return int(v.start)

    def unknown_name_error(self, name: str, causality: str) -> UserError:
        pool = self.parameters + self.inputs if causality == "parameter or input" else self.names(causality)
        base = name.split("[")[0]
        candidates = sorted({n.split("[")[0] for n in pool})
        hint = difflib.get_close_matches(base, candidates, n=3)
        return UserError(f"{self.name} has no {causality} '{name}'"
                         + (f": did you mean {' or '.join(repr(h) for h in hint)}?" if hint else ".")
                         + f" See the variables with `wormgear info {self.name}`.")

    # values
    def convert(self, name: str, raw) -> float | int | bool:
        """A user value (number, 'value unit' string, enumeration item) in FMU terms."""
        v = self.variables[name]
        what = f"{self.name}.{name}"
        if v.type == "Enumeration":
            items = [it.name for it in v.declaredType.items]
            if isinstance(raw, bool):
                raise UserError(f"{what}: expected one of {', '.join(items)}")
            if isinstance(raw, (int, float)) and float(raw).is_integer():
                return int(raw)
            if isinstance(raw, str):
                text = raw.strip()
                if re.fullmatch(r"[+-]?\d+", text):
                    return int(text)
                for i, item in enumerate(items, start=1):
                    if item.lower() == text.lower() or text.lower().endswith("." + item.lower()):
                        return i
            raise UserError(f"{what} = {raw!r}: expected one of "
                            + ", ".join(f"{item} ({i})" for i, item in enumerate(items, start=1)))
        if v.type == "Boolean":
            if isinstance(raw, bool):
                return raw
            if isinstance(raw, str) and raw.lower() in ("true", "false"):
                return raw.lower() == "true"
            raise UserError(f"{what} = {raw!r}: expected true or false")
        if v.type in ("Integer", "Int32"):
            if isinstance(raw, str) and re.fullmatch(r"\s*[+-]?\d+\s*", raw):
                return int(raw)
            if isinstance(raw, (int, float)) and not isinstance(raw, bool) and float(raw).is_integer():
                return int(raw)
            raise UserError(f"{what} = {raw!r}: expected an integer")
        return self._real(v, raw, what)

    def _real(self, v, raw, what: str) -> float:
        if isinstance(raw, bool):
            raise UserError(f"{what} = {raw!r}: expected a number")
        if isinstance(raw, (int, float)):
            value = float(raw)
        elif isinstance(raw, str):
            m = re.fullmatch(r"\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*([A-Za-z./0-9*^°%]*)\s*", raw)
            if not m:
                raise UserError(f"{what} = {raw!r}: expected a number, optionally with a unit "
                                "(e.g. '12 deg')")
            value, unit = float(m.group(1)), m.group(2)
            if unit:
                value = self._from_unit(v, value, unit, what)
        else:
            raise UserError(f"{what} = {raw!r}: expected a number")
        if not math.isfinite(value):
            raise UserError(f"{what} = {raw!r}: must be finite")
        return value

    # how engineers write the units of the FMUs, and the FMI name of each
    UNIT_ALIASES = {"Nm": "N.m", "N*m": "N.m", "Nms/rad": "N.m.s/rad", "N*m*s/rad": "N.m.s/rad",
                    "kg*m^2": "kg.m2", "kgm2": "kg.m2", "kg.m^2": "kg.m2", "kg*m2": "kg.m2",
                    "°": "deg", "degrees": "deg", "°C": "degC", "C": "degC", "rad/s^2": "rad/s2",
                    "1/min": "rpm"}

    def _from_unit(self, v, value: float, unit: str, what: str) -> float:
        base = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
        unit = self.UNIT_ALIASES.get(unit, unit)
        if base is not None and unit == base:
            return value
        if base in (None, "1") and unit == "%":   # dimensionless (its unit "1" is implied)
            return value / 100.0
        definition = self.units.get(base) if base else None
        allowed = [base] if base else []
        if definition is not None:
            for du in definition.displayUnits:
                allowed.append(du.name)
                if du.name == unit:
                    # display value = factor*value + offset
                    return (value - (du.offset or 0.0)) / (du.factor or 1.0)
        raise UserError(f"{what}: unit '{unit}' is not known here; use "
                        + (" or ".join(repr(a) for a in allowed) if allowed else "a plain number"))

    def start_values(self, parameters: dict) -> dict:
        """Validated FMU start values from a scenario's [parameters] table."""
        out = {}
        lengths = {}
        for name, raw in parameters.items():
            if isinstance(raw, (list, tuple)):
                first = f"{name}[1]"
                if first not in self.variables or self.variables[first].causality != "parameter":
                    raise self.unknown_name_error(name, "array parameter")
                for i, item in enumerate(raw, start=1):
                    element = f"{name}[{i}]"
                    if element not in self.variables:
                        size = sum(1 for n in self.variables if n.startswith(name + "["))
                        raise UserError(f"{self.name}.{name}: {len(raw)} values given, "
                                        f"the FMU holds at most {size}")
                    out[element] = self.convert(element, item)
                lengths[name] = len(raw)
                continue
            if name not in self.variables or self.variables[name].causality != "parameter":
                if name in self.variables and self.variables[name].causality == "input":
                    raise UserError(f"{self.name}.{name} is an input, not a parameter: put it "
                                    "under [inputs] (or use --set, which handles both)")
                raise self.unknown_name_error(name, "parameter")
            out[name] = self.convert(name, raw)
        tables = {n: k for n, k in lengths.items() if n in TABLE_PARAMETERS}
        if tables and "nTable" in self.variables and "nTable" not in parameters:
            if len(set(tables.values())) > 1:
                raise UserError(f"{self.name}: the temperature tables have different lengths "
                                f"({', '.join(f'{n}: {k}' for n, k in tables.items())}); "
                                "give them equal lengths")
            out["nTable"] = next(iter(tables.values()))
        return out


# --------------------------------------------------------------------------- effect

GEOMETRY_PARAMETERS = ("alpha", "lambda", "k")
EFFICIENCY_PARAMETERS = ("eta_WG", "eta_GW")
THERMAL_PARAMETERS = ("T_table", "eta_WG_table", "eta_GW_table", "nTable", "C_th", "T_start")


def parameters_not_in_effect(model: FmuModel, start_values: dict) -> dict:
    """{parameter: why it has no effect and what would use it} for the run these start
    values (FMU defaults elsewhere) describe: the friction model and parameterization pick
    some gear parameters, the case drive of the Torsen some of its own, and a Torsen in its
    stick/slip formulation does not use p_th."""
    def value(name):
        return start_values[name] if name in start_values else model.default(name)

    if "frictionModel" not in model.variables:
        return {}
    fm, fp = value("frictionModel"), value("frictionParameterization")
    names = {1: "NoMeshingLosses", 2: "ConstantEfficiency", 3: "TemperatureDependentEfficiency"}
    model_is = f"frictionModel = {names.get(fm, fm)}"
    out = {}
    for n in GEOMETRY_PARAMETERS:
        if not (fm == 2 and fp == 1):
            out[n] = (f"{model_is}" + (", frictionParameterization = Efficiencies" if fm == 2 else "")
                      + "; set frictionModel = ConstantEfficiency, frictionParameterization = "
                        "FrictionCoefficientAndGeometry to use it")
    for n in EFFICIENCY_PARAMETERS:
        if not (fm == 2 and fp == 2):
            out[n] = (f"{model_is}" + (", frictionParameterization = FrictionCoefficientAndGeometry"
                                       if fm == 2 else "")
                      + "; set frictionModel = ConstantEfficiency, frictionParameterization = "
                        "Efficiencies to use it")
    if fm != 2:
        out["frictionParameterization"] = f"{model_is}; it applies to ConstantEfficiency"
    for n in THERMAL_PARAMETERS:
        if fm != 3:
            out[n] = f"{model_is}; set frictionModel = TemperatureDependentEfficiency to use it"
    if fm == 1:
        out["p_th"] = f"{model_is}; the power threshold shapes the meshing losses"
    if model.name == "TorsenT1":
        from . import oracle
        try:
            stick_slip = fm != 1 and oracle.torsen_stick_slip(gear_parameters(model, start_values))
        except (ValueError, ZeroDivisionError, FloatingPointError):
            stick_slip = False     # invalid efficiencies: the FMU will say so
        if stick_slip:
            out["p_th"] = ("the differential uses the stick/slip limit of the mesh law for "
                           "these efficiencies (eta_GW small or negative, see docs/physics.md)")
        if value("caseDrive") == 2:
            out["w_C_start"] = "caseDrive = Speed: the case starts at w_case"
            out["tau_case"] = "caseDrive = Speed: the case follows w_case and a_case"
        else:
            out["w_case"] = "caseDrive = Torque: the case is driven by tau_case"
            out["a_case"] = "caseDrive = Torque: the case is driven by tau_case"
    return out


def gear_parameters(model: FmuModel, start_values: dict):
    """The oracle's GearParameters of a run (start values over the FMU's defaults)."""
    from . import oracle

    def value(name):
        return start_values[name] if name in start_values else model.default(name)

    n = int(value("nTable")) if "nTable" in model.variables else 0
    tables = {t: tuple(float(value(f"{t}[{i}]")) for i in range(1, n + 1)) for t in TABLE_PARAMETERS
              if f"{t}[1]" in model.variables}
    kwargs = {f.name: value("lambda" if f.name == "lambda_" else f.name)
              for f in dataclasses.fields(oracle.GearParameters)
              if ("lambda" if f.name == "lambda_" else f.name) in model.variables
              and f.name not in TABLE_PARAMETERS}
    return oracle.GearParameters(**kwargs, **tables)


def base_name(name: str) -> str:
    return name.split("[")[0]


# --------------------------------------------------------------------------- inputs

def _table(model: FmuModel, name: str, spec) -> tuple[np.ndarray, np.ndarray]:
    what = f"{model.name}.{name}"
    if isinstance(spec, dict):
        if set(spec) != {"time", "value"}:
            raise UserError(f"input {what}: a table needs exactly 'time' and 'value' lists, "
                            "e.g. { time = [0, 1], value = [0, 100] }")
        t, vals = spec["time"], spec["value"]
        if not (isinstance(t, list) and isinstance(vals, list) and len(t) == len(vals) >= 1):
            raise UserError(f"input {what}: 'time' and 'value' must be lists of equal length")
        try:
            times = np.array([float(x) for x in t])
        except (TypeError, ValueError):
            raise UserError(f"input {what}: 'time' must hold numbers [s]") from None
        if np.any(np.diff(times) < 0):
            raise UserError(f"input {what}: 'time' must not decrease")
        if len(times) >= 3 and np.any((np.diff(times)[1:] == 0) & (np.diff(times)[:-1] == 0)):
            raise UserError(f"input {what}: a time may appear at most twice (a step)")
        values = np.array([model.convert(name, x) for x in vals], dtype=float)
        return times, values
    return np.array([0.0]), np.array([float(model.convert(name, spec))])


def _side_value(times, values, t, side: str) -> float:
    hits = np.flatnonzero(times == t)
    if hits.size:
        return float(values[hits[0] if side == "left" else hits[-1]])
    return float(np.interp(t, times, values))


def input_value(model: FmuModel, name: str, spec, t: float) -> float:
    """An input of a scenario (a constant or a time table) at time t; after a step, its new
    value."""
    if name not in model.variables or model.variables[name].causality != "input":
        raise model.unknown_name_error(name, "input")
    times, values = _table(model, name, spec)
    return _side_value(times, values, t, "right")


def input_signals(model: FmuModel, inputs: dict, stop_time: float):
    """fmpy's structured input array from constants and time tables, or None."""
    if not inputs:
        return None
    tables = {}
    # every input gets a signal (its start value unless given), so fmpy warns of none
    inputs = {**{n: model.default(n) for n in model.inputs}, **inputs}
    for name, spec in inputs.items():
        if name not in model.variables or model.variables[name].causality != "input":
            if name in model.variables and model.variables[name].causality == "parameter":
                raise UserError(f"{model.name}.{name} is a parameter, not an input: put it "
                                "under [parameters]")
            raise model.unknown_name_error(name, "input")
        tables[name] = _table(model, name, spec)
    points = sorted({0.0, float(stop_time)} | {float(t) for ts, _ in tables.values() for t in ts})
    rows = []
    for t in points:
        step_here = any(np.count_nonzero(ts == t) > 1 for ts, _ in tables.values())
        sides = ("left", "right") if step_here else ("right",)
        for side in sides:
            rows.append((t, *[_side_value(ts, vs, t, side) for ts, vs in tables.values()]))
    dtype = [("time", np.float64)] + [(n, np.float64) for n in tables]
    return np.array(rows, dtype=dtype)


# --------------------------------------------------------------------------- running

class SimulationError(UserError):
    """The FMU refused the run (fmi2Error): the message carries the FMU's own log lines."""

    def __init__(self, message: str, fmu_messages: list[str]):
        super().__init__(message)
        self.fmu_messages = fmu_messages


@dataclasses.dataclass
class Result:
    scenario: Scenario
    model: str
    data: np.ndarray            # structured: time + recorded variables
    start_values: dict
    units: dict
    inputs: tuple = ()          # recorded inputs (plotted, not metrics)
    parameters: dict = dataclasses.field(default_factory=dict)  # every parameter's value
    settings: dict = dataclasses.field(default_factory=dict)    # how it ran (run_settings)

    def parameter(self, name: str, default=None):
        return self.start_values.get(name, self.parameters.get(name, default))

    def column(self, name: str) -> np.ndarray:
        return self.data[name]

    @property
    def names(self) -> list[str]:
        return list(self.data.dtype.names)


def split_overrides(model: FmuModel, overrides: dict) -> tuple[dict, dict]:
    """--set NAME=VALUE pairs into (parameters, constant inputs)."""
    params, inputs = {}, {}
    for name, value in overrides.items():
        base = name.split("[")[0]
        v = model.variables.get(name) or model.variables.get(f"{base}[1]")
        if v is None:
            raise model.unknown_name_error(name, "parameter or input")
        if v.causality not in ("input", "parameter"):
            raise UserError(f"{model.name}.{name} is an {v.causality}: only parameters and "
                            "inputs can be set")
        (inputs if v.causality == "input" else params)[name] = value
    return params, inputs


def prepare(model: FmuModel, scenario: Scenario, overrides: dict | None = None):
    """(start values, input signals, outputs to record) of a scenario: all checks done."""
    params, const_inputs = split_overrides(model, overrides or {})
    parameters = {**scenario.parameters, **params}
    start_values = model.start_values(parameters)
    inputs = dict(scenario.inputs)
    if scenario.inputs_file:
        where = Path(scenario.source).parent if scenario.source else Path(".")
        inputs = {**inputs_from_csv(model, where / scenario.inputs_file), **inputs}
    inputs.update(const_inputs)
    signals = input_signals(model, inputs, scenario.stop_time)
    if scenario.outputs is not None:
        for name in scenario.outputs:
            if name not in model.variables:
                raise model.unknown_name_error(name, "output")
        outputs = list(scenario.outputs)
    else:
        outputs = model.outputs + [n for n in model.inputs if n not in model.outputs]
    return start_values, signals, outputs


def simulate(model: FmuModel, scenario: Scenario, overrides: dict | None = None) -> Result:
    """Run a scenario through fmpy; a refused run raises SimulationError with the FMU's log."""
    import fmpy
    from fmpy.fmi1 import FMICallException

    start_values, signals, outputs = prepare(model, scenario, overrides)
    records = []

    def logger(component, instance, status, category, message):
        records.append((int(status), category.decode(errors="replace"),
                        message.decode(errors="replace")))

    try:
        data = fmpy.simulate_fmu(
            model.unzipdir, model_description=model.md, validate=False,
            fmi_type=scenario.fmi_type, start_time=0.0, stop_time=scenario.stop_time,
            step_size=scenario.step, output_interval=scenario.step,
            relative_tolerance=scenario.rtol, start_values=start_values, input=signals, output=outputs, logger=logger)
    except FMICallException as e:
        errors = [m for status, _, m in records if status >= 3] or [str(e)]
        raise SimulationError(
            f"{model.name} stopped the scenario '{scenario.name}':\n  "
            + "\n  ".join(concise_errors(errors))
            + f"\n(parameter ranges: `wormgear info {model.name}`)", errors) from None
    except RuntimeError as e:
        if "CVode" not in str(e):
            raise
        where = re.search(r"At t = ([-\d.e+]+)", str(e))
        at = f" at t = {float(where.group(1)):.6g} s" if where else ""
        raise SimulationError(
            f"{model.name}: the Model Exchange integrator (fmpy's CVode) gave up{at} in the "
            f"scenario '{scenario.name}': loosen the tolerance (--rtol, default the FMU's 1e-10) "
            "or run it as CoSimulation, whose own solver handles stiff phases",
            [str(e)]) from None
    units = {n: (model.variables[n].unit or "") if n in model.variables else "s"
             for n in data.dtype.names}
    return Result(scenario, model.name, data, start_values, units,
                  tuple(n for n in data.dtype.names if n in model.inputs),
                  {n: model.default(n) for n in model.parameters},
                  run_settings(model, scenario, start_values))


def run_settings(model: FmuModel, scenario: Scenario, start_values: dict) -> dict:
    """What decides how a run was integrated, for the result's header: the interface, the
    FMI version, the tolerance (the scenario's or --rtol, else the FMU's DefaultExperiment,
    which fmpy passes to both interfaces), fixedSteps (Co-Simulation) and the tool."""
    from . import __version__
    declared = model.md.defaultExperiment.tolerance if model.md.defaultExperiment else None
    out = {"interface": scenario.fmi_type, "fmi_version": model.md.fmiVersion,
           "tolerance": (f"{scenario.rtol:g}" if scenario.rtol is not None
                         else f"{float(declared):g} (the FMU's DefaultExperiment)" if declared
                         else "the host's default")}
    if scenario.fmi_type == "CoSimulation" and "fixedSteps" in model.variables:
        fixed = int(start_values.get("fixedSteps", model.default("fixedSteps")))
        out["fixedSteps"] = f"{fixed}" + (" (adaptive, error-controlled)" if fixed == 0 else
                                          " (fixed steps per communication step)")
    out["wormgear"] = __version__
    return out


def concise_errors(messages: list[str]) -> list[str]:
    """The FMU's error messages as a user reads them: without the FMI bookkeeping that
    follows every error (the error state and the calls that leave it), times rounded."""
    out = []
    for m in messages:
        if "error state" in m or "instance is now" in m:
            continue
        m = re.sub(r"\bt = (-?\d+\.\d{7,}(?:[eE][+-]?\d+)?)",
                   lambda g: f"t = {float(g.group(1)):.6g}", m)
        if m not in out:
            out.append(m)
    return out or messages[:1]


def write_mat(result: Result, path: Path) -> None:
    """The result as a MATLAB v4 file in the trajectory layout of Dymola's dsres.mat, which
    Dymola, OMEdit (and OMPython, DyMat, scipy.io.loadmat) open: names and units, the
    start values as constant data_1, the time series as data_2."""
    import struct
    names = result.names
    params = sorted((k, float(v)) for k, v in result.start_values.items()
                    if isinstance(v, (int, float)) and not isinstance(v, bool))
    all_names = names + [k for k, _ in params]
    run = "; ".join(f"{k} {v}" for k, v in result.settings.items())
    descriptions = [((f"time [s]; {run}" if run else "time [s]") if n == "time" else
                     f"{n} [{result.units.get(n, '')}]" if result.units.get(n) else n)
                    for n in names] + [f"{k} (start value)" for k, _ in params]

    def text(rows: list[str]) -> tuple[int, int, bytes]:
        # stored transposed ("binTrans"): one column per string
        width = max(1, max(len(r.encode()) for r in rows))
        return width, len(rows), b"".join(r.encode().ljust(width, b"\0") for r in rows)

    def matrix(f, name: str, mopt: int, mrows: int, ncols: int, payload: bytes) -> None:
        f.write(struct.pack("<5i", mopt, mrows, ncols, 0, len(name) + 1))
        f.write(name.encode() + b"\0" + payload)

    t = result.data["time"].astype(float)
    info = []
    for i, n in enumerate(names):
        info.append((0, 1, 0, -1) if n == "time" else (2, i + 1, 0, -1))
    for j, _ in enumerate(params):
        info.append((1, j + 2, 0, 0))
    data1 = np.array([[t[0], t[-1]]] + [[v, v] for _, v in params])        # rows: variables
    data2 = np.column_stack([result.data[n].astype(float) for n in names]).T
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f:
        # Aclass: 4 rows of 11 characters, blank-padded, stored by columns (this very
        # layout is what readers check for); 51 = text of 8-bit characters
        aclass = [r.ljust(11).encode() for r in ("Atrajectory", "1.1", "", "binTrans")]
        matrix(f, "Aclass", 51, 4, 11, bytes(aclass[r][c] for c in range(11) for r in range(4)))
        w, n, b = text(all_names)
        matrix(f, "name", 51, w, n, b)
        w, n, b = text(descriptions)
        matrix(f, "description", 51, w, n, b)
        matrix(f, "dataInfo", 20, 4, len(info), np.array(info, dtype="<i4").tobytes())
        matrix(f, "data_1", 0, data1.shape[0], 2, data1.T.astype("<f8").tobytes())
        matrix(f, "data_2", 0, data2.shape[0], data2.shape[1], data2.T.astype("<f8").tobytes())


def write_csv(result: Result, path: Path, metadata: dict | None = None) -> None:
    """The result as CSV: '#' lines with what was run (scenario, FMU, start values), the row
    of names, a '# units:' row (commented, so plain CSV readers skip it), then the values,
    each the shortest text that reads back to the same double."""
    path.parent.mkdir(parents=True, exist_ok=True)
    names = result.names
    table = np.column_stack([result.data[n].astype(float) for n in names])
    s = result.scenario
    head = {"scenario": s.name, "fmu": f"{result.model}.fmu ({s.fmi_type})",
            "stop_time": f"{s.stop_time:g} s", "step": f"{s.step:g} s", **result.settings,
            "start_values": json.dumps(result.start_values, sort_keys=True)}
    head.update(metadata or {})
    with open(path, "w") as f:
        for k, v in head.items():
            f.write(f"# {k}: {v}\n")
        f.write(",".join(names) + "\n")
        f.write("# units: " + ",".join(result.units.get(n, "") for n in names) + "\n")
        f.writelines(",".join(map(repr, row)) + "\n" for row in table.tolist())


def read_csv(path: Path) -> dict:
    """A result CSV back as {name: array}, with its units under 'units' and its '#' header
    under 'metadata'; plain CSVs (a row of names, then numbers) read too."""
    lines = [ln for ln in Path(path).read_text().splitlines() if ln.strip()]
    body = [ln for ln in lines if not ln.startswith("#")]
    names = [n.strip() for n in body[0].split(",")]
    units_line = next((ln for ln in lines if ln.startswith("# units: ")), None)
    data = np.array([[float(x) for x in ln.split(",")] for ln in body[1:]], dtype=float)
    data = data.reshape(len(body) - 1, len(names))
    out = {n: data[:, i] for i, n in enumerate(names)}
    out["units"] = dict(zip(names, units_line[len("# units: "):].split(","))) if units_line else {}
    out["metadata"] = dict(ln[2:].split(": ", 1) for ln in lines
                           if ln.startswith("# ") and ": " in ln and not ln.startswith("# units: "))
    return out


def inputs_from_csv(model: FmuModel, path: Path) -> dict:
    """Input tables from a CSV file, fmpy style: a 'time' column and one column per input
    (linear between rows, a repeated time a step); columns of the FMU's outputs (of an
    earlier run, say) are left out, a column that names no variable of the FMU is an error
    (with the input it may mean). {input: {time, value}}."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"inputs file {path}: no such file")
    try:
        table = read_csv(path)
    except (ValueError, IndexError):
        raise UserError(f"inputs file {path}: expected a row of names (time, then inputs) and "
                        "rows of numbers") from None
    if "time" not in table:
        raise UserError(f"inputs file {path}: needs a 'time' column [s]")
    columns = [n for n in table if n not in ("time", "units", "metadata")]
    for name in columns:
        if name not in model.variables:   # a typo would leave its input silently at 0
            raise UserError(f"inputs file {path}, column '{name}': "
                            + str(model.unknown_name_error(name, "input")))
        if model.variables[name].causality == "parameter":
            raise UserError(f"inputs file {path}, column '{name}': a parameter, not an input of "
                            f"{model.name}; set it with --set {name}=VALUE or in [parameters]")
    used = [n for n in columns if n in model.inputs]
    if not used:
        raise UserError(f"inputs file {path}: no column names an input of {model.name} "
                        f"({', '.join(model.inputs)}); its columns: {', '.join(columns)}")
    t = table["time"]
    if np.any(np.diff(t) < 0) or not np.all(np.isfinite(t)):
        raise UserError(f"inputs file {path}: 'time' must be finite and must not decrease")
    if len(t) and t[0] > 0.0:
        raise UserError(f"inputs file {path}: its first row is at t = {t[0]:g} s, after the start "
                        "of the run (t = 0), which would hold that row back to t = 0: add a row "
                        "at t = 0 with the values the inputs have before it")
    return {n: {"time": t.tolist(), "value": table[n].tolist()} for n in used}


# --------------------------------------------------------------------------- summaries

def _slipping(result: Result) -> np.ndarray:
    """Rows of a TorsenT1 run where the axles slip: the FMU's `slipping` output where it was
    recorded (both formulations), else in the stick/slip formulation (the run locks at some
    point) whenever it is not locked, in the smooth one where the mesh power is well above
    p_th (below it the law is still passing from locked to slipping)."""
    d = result.data
    if "slipping" in result.names:
        slip = d["slipping"].astype(bool)
        return slip & (d["w_d"] != 0) if "w_d" in result.names else slip
    if "locked" in result.names and np.any(d["locked"]):
        return (~d["locked"].astype(bool)) & (d["w_d"] != 0) if "w_d" in result.names \
            else ~d["locked"].astype(bool)
    p_th = result.start_values.get("p_th", 1.0)
    return np.abs(d["p_mesh_L"]) > 20.0 * p_th


def metrics(result: Result) -> dict:
    """Numbers that characterise a run: every recorded variable at the end, plus a few
    model-specific ones (the columns of a sweep's results table)."""
    d = result.data
    out = {f"{n}_end": float(d[n][-1]) for n in result.names
           if n != "time" and n not in result.inputs}
    if "P_loss" in result.names:
        out["P_loss_mean"] = float(np.mean(d["P_loss"]))
    if "T" in result.names:
        out["T_rise"] = float(d["T"][-1] - d["T"][0])
    if result.model == "TorsenT1" and {"bias_ratio", "p_mesh_L"} <= set(result.names):
        slip = _slipping(result)
        out["slip_fraction"] = float(np.mean(slip))
        b = d["bias_ratio"][slip]
        out["bias_ratio_mean"] = float(np.mean(b)) if b.size else float("nan")
        out["bias_ratio_min"] = float(np.min(b)) if b.size else float("nan")
        out["bias_ratio_max"] = float(np.max(b)) if b.size else float("nan")
    if result.model == "TorsenT1" and {"eta_WG_eff", "eta_GW_eff"} <= set(result.names):
        prod = d["eta_WG_eff"][-1] * d["eta_GW_eff"][-1]
        out["bias_ratio_theory_end"] = float(1.0 / prod) if prod > 0 else float("inf")
    if result.model == "WormDrive" and "a_S" in result.names:
        out["a_S_mean"] = float(np.mean(d["a_S"]))
    return out


def bias_prediction(result: Result) -> dict | None:
    """The slipping Torsen's bias compared like with like, instant by instant: the FMU's
    bias ratio, the mesh law alone 1/(eta_WG*eta_GW), and the mesh law with the bearing
    losses, T_fast = eta^2*T_slow - [mu_SC*(1 + eta^2) + 2*eta_WG*mu_WC*R^2]*|w_d|
    (eta^2 = eta_WG*eta_GW), over the rows where the axles slip."""
    d = result.data
    need = {"w_L", "w_R", "w_d", "tau_axle_L", "tau_axle_R", "bias_ratio", "eta_WG_eff",
            "eta_GW_eff", "p_mesh_L"}
    if result.model != "TorsenT1" or not need <= set(result.names):
        return None
    slip = _slipping(result)
    eta2 = d["eta_WG_eff"] * d["eta_GW_eff"]
    slip &= eta2 > 0
    if not slip.any():
        return None
    left_fast = np.abs(d["w_L"]) > np.abs(d["w_R"])
    t_slow = np.abs(np.where(left_fast, d["tau_axle_R"], d["tau_axle_L"]))[slip]
    e2, e_wg, w_d = eta2[slip], d["eta_WG_eff"][slip], np.abs(d["w_d"][slip])
    mu_SC, mu_WC = result.parameter("mu_SC", 0.0), result.parameter("mu_WC", 0.0)
    R = result.parameter("ratio", 1.0)
    t_fast = e2 * t_slow - (mu_SC * (1.0 + e2) + 2.0 * e_wg * mu_WC * R * R) * w_d
    with np.errstate(divide="ignore", invalid="ignore"):
        predicted = np.where(t_fast > 0, t_slow / t_fast, np.nan)
    bias = d["bias_ratio"][slip]
    return {"bias": bias, "mesh_only": 1.0 / e2, "predicted": predicted,
            "deviation": float(np.nanmax(np.abs(bias - predicted))) if np.isfinite(predicted).any()
            else float("nan")}


def locked_split_line(result: Result) -> str:
    """A Torsen not slipping at the end: its torque split, the split's ratio and the capacity
    of the worm friction (the bias ratio 1/(eta_WG*eta_GW), any split when self-locking)."""
    d = result.data
    left, right = float(d["tau_axle_L"][-1]), float(d["tau_axle_R"][-1])
    small, large = sorted((abs(left), abs(right)))
    ratio = f"{large / small:.3g}" if small > 0 else "unbounded"
    prod = float(d["eta_WG_eff"][-1] * d["eta_GW_eff"][-1]) if "eta_WG_eff" in result.names else math.nan
    capacity = (f"a capacity (bias ratio 1/(eta_WG*eta_GW)) of {1.0 / prod:.3g}" if prod > 0 else
                "a self-locking differential, which carries any split" if prod <= 0 else "")
    signs = " (torques of opposite signs)" if left * right < 0 else ""
    return (f"  not slipping at end: torque split left {left:.1f} N.m / right {right:.1f} N.m, ratio "
            f"{ratio}{signs}" + (f" against {capacity}" if capacity else ""))


METRIC_UNITS = {"slip_fraction": "-", "T_rise": "K"}


def column_unit(model: FmuModel, column: str) -> str:
    """The unit of a sweep table's column: a parameter, or a metric of metrics()."""
    if column in METRIC_UNITS:
        return METRIC_UNITS[column]
    if column.startswith("bias_ratio"):
        return "-"
    name = re.sub(r"_(end|mean|min|max)$", "", column)
    v = model.variables.get(name) or model.variables.get(f"{name}[1]")
    if v is None:
        return ""
    return v.unit or (v.declaredType.unit if v.declaredType is not None else "") or "-"


def summary_lines(result: Result, overrides: list[str] | None = None) -> list[str]:
    """A short human-readable account of a run; overrides (NAME=VALUE as given) are
    stated after the scenario's description, which speaks of the scenario as filed."""
    d, m, s = result.data, metrics(result), result.scenario
    lines = [f"{s.name}: {result.model}.fmu ({s.fmi_type}), {s.stop_time:g} s in steps of {s.step:g} s"]
    if s.description:
        lines.append(textwrap.fill(" ".join(s.description.split()), width=92,
                                   initial_indent="  ", subsequent_indent="  "))
    if overrides:
        lines.append(textwrap.fill("changed from the scenario as described: " + ", ".join(overrides),
                                   width=92, initial_indent="  ", subsequent_indent="    "))

    def has(*names):
        return all(n in result.names for n in names)

    if result.model == "TorsenT1" and has("w_L", "w_R", "tau_axle_L", "tau_axle_R"):
        lines.append(f"  axle speeds at end      left {m['w_L_end']:9.2f} rad/s   right {m['w_R_end']:9.2f} rad/s")
        lines.append(f"  axle torques at end     left {m['tau_axle_L_end']:9.1f} N.m     right {m['tau_axle_R_end']:9.1f} N.m")
        if "bias_ratio_mean" in m:
            if m["slip_fraction"] > 0:
                lines.append(f"  bias ratio while slipping {m['bias_ratio_min']:.3f} .. {m['bias_ratio_max']:.3f}"
                             f" (mean {m['bias_ratio_mean']:.3f}, slipping {100 * m['slip_fraction']:.0f}% of the time)")
                b = bias_prediction(result)
                if b is not None:
                    lines.append(f"    mesh friction alone, 1/(eta_WG*eta_GW) at the same instants: "
                                 f"{np.min(b['mesh_only']):.3f} .. {np.max(b['mesh_only']):.3f}")
                    if math.isfinite(b["deviation"]) and (result.parameter("mu_SC", 0.0)
                                                          or result.parameter("mu_WC", 0.0)):
                        lines.append("    with the bearing losses, T_fast = eta^2*T_slow - [mu_SC*(1+eta^2)"
                                     " + 2*eta_WG*mu_WC*R^2]*|w_d|,")
                        lines.append(f"    the same instants give {np.nanmin(b['predicted']):.3f} .. "
                                     f"{np.nanmax(b['predicted']):.3f} (largest difference to the FMU "
                                     f"{b['deviation']:.1e})")
            else:
                lines.append("  the axles never slipped: they turned as one (or crept within the "
                             "mesh law's power threshold)")
            if not _slipping(result)[-1]:
                lines.append(locked_split_line(result))
    if result.model == "WormDrive" and has("w_S", "w_P", "a_S"):
        lines.append(f"  speeds at end           sun {m['w_S_end']:10.4g} rad/s   worm {m['w_P_end']:10.4g} rad/s")
        lines.append(f"  sun acceleration        mean {m['a_S_mean']:10.4g} rad/s2, at end {m['a_S_end']:10.4g} rad/s2")
    if result.model == "SunPlanetWormGear" and has("w_S", "tau_P", "tau_C"):
        lines.append(f"  at end                  w_S {m['w_S_end']:.4g} rad/s, tau_P {m['tau_P_end']:.4g} N.m, "
                     f"tau_C {m['tau_C_end']:.4g} N.m")
    if has("eta_WG_eff", "eta_GW_eff"):
        lines.append(f"  efficiencies at end     eta_WG {m['eta_WG_eff_end']:.4f}  eta_GW {m['eta_GW_eff_end']:.4f}"
                     + (f"   1/(eta_WG*eta_GW) = {m['bias_ratio_theory_end']:.3f}"
                        if math.isfinite(m.get("bias_ratio_theory_end", math.inf)) else ""))
    if has("P_loss"):
        e = f", dissipated {m['E_loss_end'] / 1e3:.3f} kJ" if has("E_loss") else ""
        lines.append(f"  loss power              at end {m['P_loss_end'] / 1e3:.3f} kW, "
                     f"mean {m['P_loss_mean'] / 1e3:.3f} kW{e}")
    if has("T") and np.ptp(d["T"]) > 0:   # a constant temperature says nothing
        lines.append(f"  temperature             {d['T'][0] - 273.15:.2f} -> {d['T'][-1] - 273.15:.2f} degC"
                     f" (rise {m['T_rise']:.3f} K)")
    return lines
