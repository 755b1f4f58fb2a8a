"""Torsen T-1 cases with every load applied from t = 0, as most vehicle models apply them:
as steps (constant from the start) and as ramps (from zero over RAMP_TIME). The Modelica
component runs them in rumoca and omc, and the TorsenT1 FMU is the reference."""
from __future__ import annotations

RAMP_TIME = 0.2   # s
STOP_TIME = 1.5   # s

def torsen_bench(name: str, differential: str, J_C: float, J_R: float, tau_case: str,
                 tau_left: str, tau_right: str, description: str = "") -> str:
    """A Modelica bench of the TorsenT1 component: a driven case inertia, a left axle of
    1.2 kg.m2 (its angle and speed fixed at 0) and a right one, torques given as expressions."""
    comment = f' "{description}"' if description else ""
    return f"""
model {name}{comment}
  WormGear.Components.TorsenT1 differential({differential});
  WormGear.Components.Inertia caseInertia(J={J_C}, phi(start=0, fixed=true), w(start=0, fixed=true));
  WormGear.Components.Inertia leftAxle(J=1.2, phi(start=0, fixed=true), w(start=0, fixed=true));
  WormGear.Components.Inertia rightAxle(J={J_R});
  WormGear.Sources.Torque caseTorque(tau={tau_case});
  WormGear.Sources.Torque leftLoad(tau={tau_left});
  WormGear.Sources.Torque rightLoad(tau={tau_right});
equation
  connect(caseTorque.flange, caseInertia.flange_a);
  connect(caseInertia.flange_b, differential.carrier);
  connect(leftLoad.flange, leftAxle.flange_a);
  connect(leftAxle.flange_b, differential.left);
  connect(differential.right, rightAxle.flange_a);
  connect(rightLoad.flange, rightAxle.flange_b);
end {name};
"""

SHAPES = {"step": "1.0", "ramp": f"min(time/{RAMP_TIME!r}, 1.0)"}

# the stick/slip set (bias 1/(0.75*0.15) = 8.9) and a self-locking one, in drive and coast,
# with traction ratios beyond the bias (slips at once), within it (stays locked) and of
# opposite signs (a pushed wheel)
CASES = {
    "slips-left": dict(eta_GW=0.15, tau_case=160.0, tau_left=-10.0, tau_right=-150.0),
    "slips-right": dict(eta_GW=0.15, tau_case=160.0, tau_left=-150.0, tau_right=-10.0),
    "locked": dict(eta_GW=0.15, tau_case=160.0, tau_left=-70.0, tau_right=-90.0),
    "coast-slips": dict(eta_GW=0.15, tau_case=-160.0, tau_left=10.0, tau_right=150.0),
    "opposite-signs": dict(eta_GW=0.15, tau_case=-6.4, tau_left=66.8, tau_right=-73.2),
    "self-locking": dict(eta_GW=-0.1, tau_case=160.0, tau_left=-10.0, tau_right=-150.0),
    "self-locking-coast": dict(eta_GW=-0.1, tau_case=-160.0, tau_left=10.0, tau_right=150.0),
}


def source(case: str, shape: str, name: str) -> str:
    c, ramp = CASES[case], SHAPES[shape]
    return torsen_bench(name, f"ratio=4, eta_WG=0.75, eta_GW={c['eta_GW']!r}", 0.1, 1.2,
                        f"{c['tau_case']!r}*{ramp}", f"{c['tau_left']!r}*{ramp}",
                        f"{c['tau_right']!r}*{ramp}")


def fmu_reference(fmu_path: str, case: str, shape: str, step: float = 1e-3) -> dict:
    """The FMU in Co-Simulation, the inputs held over each step at their mid-step value (the
    ramp to second order in the step)."""
    from fmu_helpers import co_simulate
    c = CASES[case]
    start = dict(ratio=4.0, eta_WG=0.75, eta_GW=c["eta_GW"], J_C=0.1, J_L=1.2, J_R=1.2)

    def inputs(t):
        scale = 1.0 if shape == "step" else min((t + 0.5 * step) / RAMP_TIME, 1.0)
        return {k: c[k] * scale for k in ("tau_case", "tau_left", "tau_right")}
    return co_simulate(fmu_path, start, inputs, STOP_TIME, step, ["w_d", "locked"])


def compare(r: dict, f: dict, prefix: str = "differential.") -> None:
    """The component's result r against the FMU's f: the same mode at every sample off the
    first one, the same slip speed at the end."""
    import numpy as np
    import pytest
    locked = np.interp(f["time"], r["time"], r[prefix + "locked"]) > 0.5
    assert np.array_equal(locked[1:], f["locked"][1:] > 0.5)
    assert r[prefix + "w_d"][-1] == pytest.approx(f["w_d"][-1], rel=1e-3, abs=1e-6)
