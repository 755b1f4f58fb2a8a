"""Checks of what a user gives that are not errors of the FMU but usually mistakes: a value
without its unit far outside the physical range of the SI unit it is read in, and an input
that an inputs file leaves out. Each returns the warnings as text; the command line prints
them (an input nobody gives a value raises a UserError)."""
from __future__ import annotations

import math
import re

from .errors import UserError

# Below this a temperature in K is no operating temperature of a gear: a number meant in degC.
LOWEST_TEMPERATURE = 150.0   # [K]


def _plain_number(raw) -> float | None:
    """The value of a number given without a unit (a number, or a string of one), else None."""
    if isinstance(raw, bool):
        return None
    if isinstance(raw, (int, float)):
        return float(raw)
    if isinstance(raw, str) and re.fullmatch(r"\s*[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?\s*", raw):
        return float(raw)
    return None


def _unit_of(variable) -> str:
    return variable.unit or (variable.declaredType.unit if variable.declaredType is not None else "") or ""


def _hint(name: str, unit: str, x: float) -> str | None:
    if unit == "K" and x < LOWEST_TEMPERATURE:
        return (f"{name} = {x:g} is read in K, the SI unit ({x - 273.15:.2f} degC); "
                f"for degrees Celsius write \"{name}={x:g} degC\"")
    if unit in ("1", "") and name.startswith("eta") and 1.0 < x <= 100.0:  # "1": not in the XML
        return (f"{name} = {x:g}: an efficiency is a fraction (0.9 for 90 %); "
                f"did you mean {x / 100:g} (or \"{name}={x:g} %\")?")
    if unit == "rad" and abs(x) > 2.0 * math.pi:
        return (f"{name} = {x:g} is read in rad, the SI unit ({math.degrees(x):.4g} deg, more "
                f"than a full turn); for degrees write \"{name}={x:g} deg\"")
    return None


def unit_warnings(model, values: dict) -> list[str]:
    """Warnings for the values of `values` ({parameter or input: value as given}) that carry
    no unit and lie far outside the physical range of their SI unit."""
    out = []
    for name, raw in values.items():
        base = name.split("[")[0]
        variable = model.variables.get(name) or model.variables.get(f"{base}[1]")
        if variable is None or variable.type != "Real":
            continue
        unit = _unit_of(variable)
        for item in raw if isinstance(raw, (list, tuple)) else [raw]:
            x = _plain_number(item)
            hint = _hint(base, unit, x) if x is not None else None
            if hint:
                out.append(hint)
                break
    return out


def inputs_left_out(model, file_inputs: dict, scenario_inputs: dict, set_inputs: dict,
                    start_values: dict, path) -> list[str]:
    """The inputs an inputs file has no column for: a warning for each that takes its value
    from the scenario, a UserError for one that nothing gives a value (it would stay at its
    default, 0, unnoticed). Inputs the run does not use and inputs set with --set pass."""
    from .scenarios import parameters_not_in_effect
    idle = set(parameters_not_in_effect(model, start_values))
    friction = start_values.get("frictionModel", model.default("frictionModel")
                                if "frictionModel" in model.variables else None)
    if friction != 3:          # the heat port exists with temperature-dependent friction only
        idle.add("Q_flow")
    warnings, missing = [], []
    for name in model.inputs:
        if name in file_inputs or name in set_inputs or name in idle:
            continue
        if name in scenario_inputs:
            warnings.append(f"inputs file {path} has no column {name}: it follows the "
                            "scenario's [inputs]")
        else:
            missing.append(name)
    if missing:
        raise UserError(f"inputs file {path} has no column for {', '.join(missing)}, and the "
                        "scenario gives no value: add the column(s), or set a constant with "
                        + " ".join(f"--set {n}=VALUE" for n in missing))
    return warnings
