"""Linearization of an FMU at an operating point: A, B, C, D from its exact directional
derivatives (fmi2GetDirectionalDerivative / fmi3GetDirectionalDerivative).

    der(dx) = A*dx + B*du        dy = C*dx + D*du

with x the continuous states, u the Real inputs and y the Real outputs. The operating
point is given as states and inputs (a state with a start parameter `<state>_start` starts
there, so that a hybrid model's modes follow from it at initialization), or as a scenario
at a time: the scenario runs to that time and its states and inputs become the point.
"""
from __future__ import annotations

import ctypes
import dataclasses
import shutil
import tempfile
from pathlib import Path

import numpy as np

from .errors import UserError


@dataclasses.dataclass
class Linearization:
    """A, B, C, D with the names and units of their rows and columns, at one point."""
    model: str
    states: list
    inputs: list
    outputs: list
    units: dict
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    dx0: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    time: float | None = None
    source: str = ""
    method: str = "exact"   # or "central differences" (an FMU without directional derivatives)

    def eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvals(self.A) if self.A.size else np.zeros(0)

    @staticmethod
    def time_constant(eigenvalue: complex) -> float:
        """-1/Re(lambda) [s]: positive for a decaying mode, inf for an integrator (0),
        negative for a growing one."""
        re = float(np.real(eigenvalue))
        return float("inf") if re == 0.0 else -1.0 / re

    def frequency_response(self, input_name: str, output_name: str, omega) -> np.ndarray:
        """G(j*omega) = C*(j*omega*I - A)^-1*B + D from one input to one output (an output
        or a state)."""
        j = self._index(self.inputs, input_name, "input")
        if output_name in self.outputs:
            c, d = self.C[self._index(self.outputs, output_name, "output")], \
                self.D[self._index(self.outputs, output_name, "output"), j]
        else:
            c = np.eye(len(self.states))[self._index(self.states, output_name, "output or state")]
            d = 0.0
        n = len(self.states)
        return np.array([c @ np.linalg.solve(1j * w * np.eye(n) - self.A, self.B[:, j]) + d
                         for w in np.atleast_1d(omega)])

    def _index(self, names, name, what) -> int:
        if name not in names:
            raise UserError(f"{self.model} has no {what} '{name}' in this linearization; "
                            f"choose from {', '.join(names)}")
        return names.index(name)

    # ---------------------------------------------------------------- reports

    def matrices(self):
        """(name, matrix, row names, column names) of A, B, C, D."""
        return [("A", self.A, [f"der({s})" for s in self.states], self.states),
                ("B", self.B, [f"der({s})" for s in self.states], self.inputs),
                ("C", self.C, self.outputs, self.states),
                ("D", self.D, self.outputs, self.inputs)]

    def unit_of(self, name: str) -> str:
        return self.units.get(name, "") or "1"

    def report(self) -> str:
        where = f" at t = {self.time:g} s" if self.time is not None else ""
        lines = [f"{self.model}: linearization{where} ({self.source})" if self.source
                 else f"{self.model}: linearization{where}",
                 f"Jacobians: {self._method_text()}", "operating point:"]
        lines += [f"  {n} = {v:.6g} {self.unit_of(n)}" for n, v in zip(self.states, self.x0)]
        lines += [f"  {n} = {v:.6g} {self.unit_of(n)} (input)" for n, v in zip(self.inputs, self.u0)]
        for name, m, rows, cols in self.matrices():
            lines.append(f"{name} ({len(rows)} x {len(cols)}):")
            if not m.size:
                continue
            width = max(12, *(len(c) + 2 for c in cols))
            lines.append(" " * 16 + "".join(f"{c:>{width}}" for c in cols))
            for r, row in zip(rows, m):
                lines.append(f"  {r:<14}" + "".join(f"{v + 0.0:>{width}.5g}" for v in row))
        lines.append("eigenvalues of A (time constant -1/Re; oscillating: natural frequency "
                     "and damping ratio):")
        for ev in sorted(self.eigenvalues(), key=lambda e: (np.real(e), np.imag(e))):
            tc = self.time_constant(ev)
            text = "integrator" if np.isinf(tc) else (f"{tc:.6g} s" if tc > 0 else f"unstable, "
                                                      f"grows e-fold in {-tc:.6g} s")
            if np.imag(ev) != 0.0:
                text += f", {abs(ev):.6g} rad/s, damping {-np.real(ev) / abs(ev):.4g}"
            lines.append(f"  {complex(ev).real:.6g}{complex(ev).imag:+.6g}j  {text}")
        return "\n".join(lines)

    def _method_text(self) -> str:
        if self.method == "exact":
            return "exact (the FMU's directional derivatives)"
        return "central differences (the FMU provides no directional derivatives)"

    def write_csv(self, path: Path) -> list[Path]:
        """One CSV per matrix (<stem>_A.csv ...): a header row of column names, a row of
        column units, then one row per row name with its unit."""
        path = Path(path)
        written = []
        for name, m, rows, cols in self.matrices():
            out = path.with_name(f"{path.stem}_{name}.csv")
            lines = ["row,unit," + ",".join(cols),
                     "unit,," + ",".join(self.unit_of(c) for c in cols)]
            for r, row in zip(rows, m.reshape(len(rows), len(cols))):
                unit = self._row_unit(r)
                lines.append(f"{r},{unit}," + ",".join(repr(float(v)) for v in row))
            out.write_text("\n".join(lines) + "\n")
            written.append(out)
        return written

    def _row_unit(self, row: str) -> str:
        if row.startswith("der("):
            from .fmubuild import DERIVATIVE_UNIT
            unit = self.units.get(row[4:-1], "")
            return DERIVATIVE_UNIT.get(unit, f"{unit or '1'}/s")
        return self.unit_of(row)

    def write_mat(self, path: Path) -> Path:
        """A, B, C, D, the operating point and the names (char matrices) in MATLAB v4."""
        path = Path(path)
        with open(path, "wb") as f:
            for name, m in (("A", self.A), ("B", self.B), ("C", self.C), ("D", self.D),
                            ("x0", self.x0[:, None]), ("u0", self.u0[:, None]),
                            ("y0", self.y0[:, None])):
                _mat4_matrix(f, name, np.atleast_2d(m) if m.size else np.zeros((0, 0)))
            for name, names in (("stateName", self.states), ("inputName", self.inputs),
                                ("outputName", self.outputs)):
                _mat4_text(f, name, names)
        return path


def _mat4_matrix(f, name: str, m: np.ndarray) -> None:
    rows, cols = m.shape
    header = np.array([0, rows, cols, 0, len(name) + 1], dtype="<i4")
    f.write(header.tobytes() + name.encode() + b"\0")
    f.write(np.asarray(m, dtype="<f8").T.tobytes())


def _mat4_text(f, name: str, names: list) -> None:
    width = max((len(n) for n in names), default=0)
    codes = np.array([[ord(c) for c in n.ljust(width)] for n in names], dtype="<f8")
    codes = codes.reshape(len(names), width)
    header = np.array([1, len(names), width, 0, len(name) + 1], dtype="<i4")  # 1: text
    f.write(header.tobytes() + name.encode() + b"\0")
    f.write(codes.T.tobytes())


# --------------------------------------------------------------------------- the FMU side

class ModelExchangePoint:
    """An FMU's Model Exchange interface (FMI 2.0 or 3.0) held at one operating point:
    its derivatives, outputs and exact directional derivatives there, and the point
    moved (for a check by differences)."""

    def __init__(self, fmu_path, parameters: dict | None = None, states: dict | None = None,
                 inputs: dict | None = None):
        from fmpy import extract, read_model_description
        from fmpy.fmi1 import FMICallException
        self.md = read_model_description(str(fmu_path))
        self._owned = not Path(fmu_path).is_dir()   # an unzipped FMU is used where it is
        self._dir = (extract(str(fmu_path), tempfile.mkdtemp(prefix="wormgear-lin-"))
                     if self._owned else str(fmu_path))
        self.fmi3 = self.md.fmiVersion.startswith("3")
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.state_names = [d.variable.derivative.name for d in self.md.derivatives]
        self.derivative_names = [d.variable.name for d in self.md.derivatives]
        self.input_names = [v.name for v in self.md.modelVariables
                            if v.causality == "input" and v.type in ("Real", "Float64")]
        self.output_names = [v.name for v in self.md.modelVariables
                             if v.causality == "output" and v.type in ("Real", "Float64")]
        self.messages = []
        states, inputs, parameters = dict(states or {}), dict(inputs or {}), dict(parameters or {})
        for name in states:
            if name not in self.state_names:
                raise UserError(f"{self.md.modelName} has no state '{name}'; its states are "
                                f"{', '.join(self.state_names)}")
        for name in inputs:
            if name not in self.input_names:
                raise UserError(f"{self.md.modelName} has no Real input '{name}'; its inputs "
                                f"are {', '.join(self.input_names)}")
        # a state with a start parameter starts at the point: modes follow at initialization
        later = {}
        for name, value in states.items():
            if f"{name}_start" in self.variables:
                parameters[f"{name}_start"] = value
            else:
                later[name] = value
        try:
            self._open(parameters, inputs)
            if later:
                x = self.states()
                for name, value in later.items():
                    x[self.state_names.index(name)] = value
                self.set_states(x)
        except FMICallException as e:
            errors = [m for status, m in self.messages if status >= 3] or [str(e)]
            self.close()
            raise UserError(f"{self.md.modelName} refused the operating point:\n  "
                            + "\n  ".join(errors)) from None

    def _open(self, parameters: dict, inputs: dict) -> None:
        from fmpy.fmi2 import FMU2Model
        from fmpy.fmi3 import FMU3Model
        ident = self.md.modelExchange.modelIdentifier
        cls = FMU3Model if self.fmi3 else FMU2Model
        self.fmu = cls(guid=self.md.guid, unzipDirectory=self._dir, modelIdentifier=ident,
                       instanceName="linearize")
        if self.fmi3:
            self.fmu.instantiate(logMessage=lambda env, status, cat, msg:
                                 self.messages.append((int(status), msg.decode())))
        else:
            from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                                   fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
            from fmpy.fmi1 import calloc, free
            self._logger = fmi2CallbackLoggerTYPE(
                lambda env, inst, status, cat, msg: self.messages.append((int(status), msg.decode())))
            cb = fmi2CallbackFunctions()
            cb.logger = self._logger
            cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            self._callbacks = cb
            self.fmu.instantiate(callbacks=cb)
        self._set_start(parameters)
        self.set_inputs({**{n: float(self.variables[n].start) for n in self.input_names}, **inputs})
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=0.0)
            self.fmu.exitInitializationMode()
            self.fmu.updateDiscreteStates()
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()
            self.fmu.newDiscreteStates()
        self.fmu.enterContinuousTimeMode()

    def _set_start(self, values: dict) -> None:
        for name, value in list(values.items()):
            if isinstance(value, (list, tuple)):   # an array parameter, element by element
                self._set_start({f"{name}[{i}]": item for i, item in enumerate(value, start=1)})
                continue
            v = self.variables.get(name)
            if v is None:
                raise UserError(f"{self.md.modelName} has no parameter '{name}'")
            vr = [v.valueReference]
            if v.type in ("Real", "Float64"):
                (self.fmu.setFloat64 if self.fmi3 else self.fmu.setReal)(vr, [float(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean(vr, [bool(value)])
            elif v.type == "Enumeration" and self.fmi3:
                self.fmu.setInt64(vr, [int(value)])
            else:
                (self.fmu.setInt32 if self.fmi3 else self.fmu.setInteger)(vr, [int(value)])

    def close(self) -> None:
        fmu = getattr(self, "fmu", None)
        if fmu is not None:
            try:
                fmu.terminate()
            except Exception:
                pass
            fmu.freeInstance()
            self.fmu = None
        if self._owned:
            shutil.rmtree(self._dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # values at the point
    def vr(self, name: str) -> int:
        return self.variables[name].valueReference

    def get(self, names) -> np.ndarray:
        get = self.fmu.getFloat64 if self.fmi3 else self.fmu.getReal
        return np.array(get([self.vr(n) for n in names]), dtype=float) if names else np.zeros(0)

    def set_inputs(self, values: dict) -> None:
        if values:
            (self.fmu.setFloat64 if self.fmi3 else self.fmu.setReal)(
                [self.vr(n) for n in values], [float(v) for v in values.values()])

    def states(self) -> np.ndarray:
        n = len(self.state_names)
        x = (ctypes.c_double * n)()
        (self.fmu.getContinuousStates)(x, n)
        return np.array(x[:], dtype=float)

    def set_states(self, x) -> None:
        n = len(self.state_names)
        self.fmu.setContinuousStates((ctypes.c_double * n)(*x), n)

    def derivatives(self) -> np.ndarray:
        n = len(self.state_names)
        dx = (ctypes.c_double * n)()
        (self.fmu.getContinuousStateDerivatives if self.fmi3 else self.fmu.getDerivatives)(dx, n)
        return np.array(dx[:], dtype=float)

    def directional(self, unknowns, knowns, seed) -> np.ndarray:
        return np.array(self.fmu.getDirectionalDerivative(
            [self.vr(n) for n in unknowns], [self.vr(n) for n in knowns], list(seed)), dtype=float)

    @property
    def exact(self) -> bool:
        """True if the FMU declares directional derivatives for Model Exchange (read from
        its model description: fmpy 0.3 does not keep the FMI 3.0 attribute)."""
        if not hasattr(self, "_exact"):
            import xml.etree.ElementTree as ET
            root = ET.parse(Path(self._dir) / "modelDescription.xml").getroot()
            me = root.find("ModelExchange")
            attribute = "providesDirectionalDerivatives" if self.fmi3 else "providesDirectionalDerivative"
            self._exact = me is not None and me.get(attribute) in ("true", "1")
        return self._exact

    def jacobian(self, unknowns, knowns) -> np.ndarray:
        """d(unknowns)/d(knowns): one exact directional derivative per column, or, for an
        FMU that provides none, central differences of its derivatives and outputs."""
        J = np.zeros((len(unknowns), len(knowns)))
        if unknowns:
            for j, k in enumerate(knowns):
                J[:, j] = (self.directional(unknowns, [k], [1.0]) if self.exact
                           else self.central_difference(unknowns, k))
        return J

    def central_difference(self, unknowns, known: str, step: float = 1e-6) -> np.ndarray:
        """d(unknowns)/d(known) by central differences (relative step), the point kept."""
        x0 = self.states()
        if known in self.state_names:
            i = self.state_names.index(known)
            h = step * max(1.0, abs(x0[i]))

            def move(d):
                x = x0.copy()
                x[i] += d
                self.set_states(x)
        else:
            u0 = self.get([known])[0]
            h = step * max(1.0, abs(u0))

            def move(d):
                self.set_inputs({known: u0 + d})
        values = []
        for d in (h, -h):
            move(d)
            values.append(self.get(unknowns))
        move(0.0)
        return (values[0] - values[1]) / (2.0 * h)

    def steady(self, names, tol: float = 1e-12, max_iterations: int = 50) -> dict:
        """Newton on the Jacobian, each step halved until the residual shrinks: the states
        `names` that make their derivatives zero, the other states and the inputs held
        (modes frozen). Returns the states found."""
        ders = [self.derivative_names[self.state_names.index(n)] for n in names]
        index = [self.state_names.index(n) for n in names]
        x = self.states()
        r = self.get(ders)
        for _ in range(max_iterations):
            J = self.jacobian(ders, names)
            scale = np.max(np.abs(J), initial=0.0) * np.max(np.abs(x[index]), initial=1.0)
            if np.max(np.abs(r), initial=0.0) <= tol * max(scale, 1.0):
                return {n: float(x[i]) for n, i in zip(names, index)}
            try:
                dx = np.linalg.solve(J, -r)
            except np.linalg.LinAlgError:
                break
            for _ in range(40):
                trial = x.copy()
                trial[index] += dx
                self.set_states(trial)
                r_trial = self.get(ders)
                if np.linalg.norm(r_trial) < np.linalg.norm(r):
                    break
                dx = 0.5 * dx
            else:
                break
            x, r = trial, r_trial
        raise UserError(f"{self.md.modelName}: no steady state of {', '.join(names)} found from "
                        f"this point (their derivatives stay at {self.get(ders)}); start nearer "
                        "to one with --state, or linearize where the motion is")


def linearize(fmu_path, parameters: dict | None = None, states: dict | None = None,
              inputs: dict | None = None, state_names=None, input_names=None,
              output_names=None, time: float | None = None, source: str = "",
              steady=None) -> Linearization:
    """A, B, C, D of an FMU at the operating point (states, inputs); every state, Real input
    and Real output unless named. steady: states whose derivatives are first brought to
    zero (Newton from the point given; the creep of a self-locking drive, the slip of a
    Torsen under a constant split), the others held."""
    if steady:
        with ModelExchangePoint(fmu_path, parameters, states, inputs) as p:
            _choose(steady, p.state_names, "state", p.md.modelName)
            states = {**(states or {}), **p.steady(list(steady))}
        source = f"{source}, steady {', '.join(steady)}" if source else f"steady {', '.join(steady)}"
    with ModelExchangePoint(fmu_path, parameters, states, inputs) as p:
        xs = _choose(state_names, p.state_names, "state", p.md.modelName)
        us = _choose(input_names, p.input_names, "input", p.md.modelName)
        ys = _choose(output_names, p.output_names, "output", p.md.modelName)
        ders = [p.derivative_names[p.state_names.index(s)] for s in xs]
        units = {v.name: v.unit or "" for v in p.md.modelVariables}
        if steady:   # restarted there, the modes follow the point: still steady?
            moving = p.get([p.derivative_names[p.state_names.index(s)] for s in steady])
            rows = p.jacobian([p.derivative_names[p.state_names.index(s)] for s in steady], steady)
            size = np.max(np.abs(rows), initial=1.0) * max(1.0, *np.abs(p.get(list(steady))))
            if np.max(np.abs(moving)) > 1e-8 * size:
                raise UserError(f"{p.md.modelName}: the steady state of {', '.join(steady)} "
                                f"found does not hold in the mode it starts in (derivatives "
                                f"{moving}); this motion has no steady state there")
        return Linearization(
            p.md.modelName, xs, us, ys, units, p.get(xs), p.get(us), p.get(ys), p.get(ders),
            p.jacobian(ders, xs), p.jacobian(ders, us), p.jacobian(ys, xs), p.jacobian(ys, us),
            time=time, source=source, method="exact" if p.exact else "central differences")


def _choose(names, available, what, model) -> list:
    if names is None:
        return list(available)
    for n in names:
        if n not in available:
            raise UserError(f"{model} has no {what} '{n}' to linearize over; choose from "
                            f"{', '.join(available)}")
    return list(names)


def linearize_scenario(model, scenario, time: float, overrides: dict | None = None,
                       **choice) -> Linearization:
    """The scenario run to `time` (its own interface and solver); its states and inputs
    there are the operating point."""
    from . import scenarios
    if not (0.0 < time <= scenario.stop_time):
        raise UserError(f"--time {time:g} is outside the scenario '{scenario.name}' "
                        f"(0 < time <= stop_time = {scenario.stop_time:g} s)")
    run = scenario.replace(stop_time=time, step=min(scenario.step, time), outputs=None)
    result = scenarios.simulate(model, run, overrides)
    start_values, _, _ = scenarios.prepare(model, run, overrides)
    state_names = [d.variable.derivative.name for d in model.md.derivatives]
    last = result.data[-1]
    states = {n: float(last[n]) for n in state_names if n in result.names}
    inputs = {n: float(last[n]) for n in model.inputs
              if n in result.names and model.variables[n].type == "Real"}
    return linearize(model.unzipdir, start_values, states, inputs, time=time,
                     source=f"scenario {scenario.name}", **choice)


def bode_plot(lin: Linearization, input_name: str, output_name: str, path: Path,
              omega=None) -> Path:
    """Magnitude and phase of the response from one input to one output, as a PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if omega is None:
        ev = np.abs(lin.eigenvalues())
        ev = ev[ev > 0]
        lo, hi = (ev.min() / 100.0, ev.max() * 100.0) if ev.size else (1e-2, 1e3)
        omega = np.logspace(np.log10(lo), np.log10(hi), 400)
    g = lin.frequency_response(input_name, output_name, omega)
    fig, (ax_m, ax_p) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    with np.errstate(divide="ignore"):
        ax_m.semilogx(omega, 20.0 * np.log10(np.abs(g)))
    ax_m.set_ylabel(f"|G| [dB re 1 {lin._row_unit(output_name)}/{lin.unit_of(input_name)}]")
    ax_m.set_title(f"{lin.model}: {input_name} -> {output_name}")
    ax_p.semilogx(omega, np.degrees(np.unwrap(np.angle(g))))
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("angular frequency [rad/s]")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
