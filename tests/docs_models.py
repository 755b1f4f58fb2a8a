"""The Modelica models of docs/modelica-tools.md and what each must show, for rumoca (with
the MSL classes swapped for WormGear's plug-compatible ones) and for omc with the MSL."""
from __future__ import annotations

import re

import numpy as np
import pytest

from wormgear import fmubuild

PAGE = fmubuild.REPO / "docs" / "modelica-tools.md"
FENCE = re.compile(r"^```modelica[^\n]*\n(.*?)^```", re.S | re.M)

MSL_TO_WORMGEAR = {
    "Modelica.Mechanics.Rotational.Components.Inertia": "WormGear.Components.Inertia",
    "Modelica.Mechanics.Rotational.Components.Fixed": "WormGear.Components.Fixed",
    "Modelica.Mechanics.Rotational.Sources.ConstantTorque": "WormGear.Sources.ConstantTorque",
    "Modelica.Mechanics.Rotational.Sources.ConstantSpeed": "WormGear.Sources.ConstantSpeed",
    "Modelica.Mechanics.Rotational.Sources.Torque": "WormGear.Sources.Torque",
    "Modelica.Thermal.HeatTransfer.Components.HeatCapacitor": "WormGear.Thermal.HeatCapacitor",
    "Modelica.Thermal.HeatTransfer.Components.ThermalConductor": "WormGear.Thermal.ThermalConductor",
    "Modelica.Thermal.HeatTransfer.Sources.FixedTemperature": "WormGear.Thermal.FixedTemperature",
    "Modelica.Thermal.HeatTransfer.Sources.PrescribedHeatFlow": "WormGear.Thermal.PrescribedHeatFlow",
}


def models() -> dict[str, str]:
    """Every `model ... end ...;` block of the page, by name."""
    out = {}
    for body in FENCE.findall(PAGE.read_text()):
        m = re.match(r"\s*model\s+(\w+)", body)
        if m:
            out[m.group(1)] = body
    return out


def with_wormgear_parts(source: str) -> str | None:
    """The model with WormGear's twins of its MSL classes; None where one has no twin."""
    for msl, own in MSL_TO_WORMGEAR.items():
        source = source.replace(msl, own)
    return None if "Modelica." in source.replace("WormGear.", "") else source


def experiment(source: str) -> dict:
    return {k: float(v) for k, v in re.findall(r"(StopTime|Interval|Tolerance)=([\d.eE+-]+)", source)}


def check(name: str, r: dict) -> None:
    """What the page says of the model, on a result r (arrays by variable name)."""
    t = r["time"]
    assert t[-1] == pytest.approx(experiment(models()[name])["StopTime"])
    loss = np.concatenate([[0.0], np.cumsum(0.5 * (r["gear.P_loss"][1:] + r["gear.P_loss"][:-1]) * np.diff(t))])
    assert loss[-1] > 1.0
    if name == "WormHoist":
        later = t > 0.2
        eta = r["gear.eta_WG_eff"][later]
        a_law = (eta * 25 * 2.0 - 20.0) / (0.5 + eta * 25**2 * 1e-3)
        # the worm bearing's viscous torque mu_WC*w_P is the only term the law leaves out
        viscous = 1e-4 * 25 * r["drum.w"][later] * 25 * eta / (0.5 + eta * 25**2 * 1e-3)
        assert np.allclose(r["drum.a"][later], a_law - viscous, rtol=1e-4, atol=1e-6)
        assert np.all(r["drum.w"][later] > 0)                     # the hoist lifts
        # the gear is at the oil's temperature, which holds the loss less the convection
        np.testing.assert_allclose(r["gear.T"], r["oil.T"], rtol=0, atol=1e-9)
        carried = np.trapezoid(2.0 * (r["oil.T"] - 293.15), t)
        assert 800.0 * (r["oil.T"][-1] - 293.15) == pytest.approx(loss[-1] - carried, rel=1e-3)
    elif name == "GearAtFixedTemperature":
        np.testing.assert_allclose(r["gear.T"], 353.15, rtol=0, atol=1e-9)
        np.testing.assert_allclose(r["gear.Q_flow"], -r["gear.P_loss"], rtol=1e-9, atol=1e-9)
    elif name == "GearCooledByConvection":
        np.testing.assert_allclose(r["gear.T"], 293.15 + r["gear.P_loss"] / 4.0, rtol=1e-9)
        assert r["gear.T"][-1] > 293.5                           # warmer than ambient
    elif name == "GearWithItsOwnMass":
        np.testing.assert_allclose(50.0 * (r["gear.T"] - 293.15), loss, rtol=1e-3, atol=1e-3)
    else:
        raise AssertionError(f"{name}: a model of {PAGE.name} without a check in tests/docs_models.py")
