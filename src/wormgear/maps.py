"""Efficiency and torque-bias maps over lead angle x friction coefficient.

Two engines compute the same numbers:

- `fmu` (the default): SunPlanetWormGear.fmu itself, one instance, reset and initialized
  once per grid point with the geometric friction parameterization; the map reads its
  `eta_WG_eff`/`eta_GW_eff` outputs. This is what a user's simulation will actually use,
  including the FMU's own parameter checks: points where the worm cannot drive
  (eta_WG <= 0) are the points the FMU rejects with fmi2Error.
- `oracle`: the closed form of physics.md in numpy (wormgear.oracle), with no FMU. Quick,
  and the independent check the tests hold the FMU's map against.

The bias ratio of a Torsen T-1 slipping with power well above p_th is 1/(eta_WG*eta_GW)
(physics.md); with eta_GW <= 0 the differential locks.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from . import oracle
from .errors import UserError


@dataclasses.dataclass
class EfficiencyMap:
    alpha_deg: float
    lam_deg: np.ndarray          # lead angles [deg], the x axis
    k: np.ndarray                # friction coefficients, the y axis
    eta_WG: np.ndarray           # shape (len(k), len(lam_deg)); NaN where rejected
    eta_GW: np.ndarray
    worm_drives: np.ndarray      # False where eta_WG <= 0 (the FMU refuses such a gear)
    engine: str
    rejections: list = dataclasses.field(default_factory=list)   # FMU messages, a sample

    @property
    def engine_label(self) -> str:
        return ("SunPlanetWormGear.fmu: eta_WG_eff, eta_GW_eff" if self.engine == "fmu"
                else "the numpy oracle, closed form")

    @property
    def self_locking(self) -> np.ndarray:
        return self.worm_drives & (np.nan_to_num(self.eta_GW, nan=1.0) <= 0.0)

    @property
    def bias_ratio(self) -> np.ndarray:
        prod = self.eta_WG * self.eta_GW
        with np.errstate(divide="ignore", invalid="ignore"):
            out = np.where(prod > 0, 1.0 / prod, np.inf)
        return np.where(self.worm_drives, out, np.nan)

    def boundary_k(self) -> np.ndarray:
        """Friction coefficient of the self-locking boundary (eta_GW = 0) per lead angle."""
        return math.cos(math.radians(self.alpha_deg)) * np.tan(np.radians(self.lam_deg))

    def rows(self) -> list[dict]:
        out = []
        br = self.bias_ratio
        for i, k in enumerate(self.k):
            for j, lam in enumerate(self.lam_deg):
                out.append(dict(alpha_deg=self.alpha_deg, lambda_deg=float(lam), k=float(k),
                                eta_WG=float(self.eta_WG[i, j]), eta_GW=float(self.eta_GW[i, j]),
                                bias_ratio=float(br[i, j]),
                                self_locking=int(self.self_locking[i, j]),
                                worm_drives=int(self.worm_drives[i, j])))
        return out

    def write_csv(self, path: Path) -> Path:
        rows = self.rows()
        path.parent.mkdir(parents=True, exist_ok=True)
        names = list(rows[0])
        with open(path, "w") as f:
            f.write(",".join(names) + "\n")
            for r in rows:
                f.write(",".join(repr(float(r[n])) if isinstance(r[n], float) else str(r[n])
                                 for n in names) + "\n")
        return path


def parse_range(text: str, what: str) -> np.ndarray:
    """'start:stop:n' (n points, ends included) or 'a,b,c'."""
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            start, stop, n = float(parts[0]), float(parts[1]), int(parts[2])
            if n < 2 or not stop > start:
                raise ValueError
            return np.linspace(start, stop, n)
        values = np.array([float(x) for x in text.split(",")])
        if values.size < 2 or np.any(np.diff(values) <= 0):
            raise ValueError
        return values
    except ValueError:
        raise UserError(f"{what} = {text!r}: give START:STOP:N (N >= 2 points, STOP > START) "
                        "or an increasing list A,B,C") from None


def check_axes(alpha_deg: float, lam_deg: np.ndarray, k: np.ndarray) -> None:
    if not 0.0 < alpha_deg < 90.0:
        raise UserError(f"--alpha {alpha_deg:g}: the pressure angle must lie in (0, 90) deg")
    if lam_deg.min() <= 0.0 or lam_deg.max() >= 90.0:
        raise UserError("--lambda: lead angles must lie in (0, 90) deg")
    if k.min() <= 0.0:
        raise UserError("--k: friction coefficients must be > 0")


def oracle_map(alpha_deg: float, lam_deg, k) -> EfficiencyMap:
    lam_deg, k = np.asarray(lam_deg, float), np.asarray(k, float)
    check_axes(alpha_deg, lam_deg, k)
    L, K = np.meshgrid(np.radians(lam_deg), k)
    eta_WG, eta_GW = oracle.geometry_efficiencies(math.radians(alpha_deg), L, K)
    drives = eta_WG > 0.0
    return EfficiencyMap(alpha_deg, lam_deg, k, np.where(drives, eta_WG, np.nan),
                         np.where(drives, eta_GW, np.nan), drives, "oracle")


def fmu_map(fmu_path: Path, alpha_deg: float, lam_deg, k, progress=None) -> EfficiencyMap:
    """The map from SunPlanetWormGear.fmu: one instance, reset per point."""
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                           fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE)
    from fmpy.fmi1 import calloc, free
    from fmpy.logging import addLoggerProxy
    from ctypes import byref

    from .scenarios import FmuModel

    lam_deg, k = np.asarray(lam_deg, float), np.asarray(k, float)
    check_axes(alpha_deg, lam_deg, k)
    model = FmuModel.open(fmu_path)
    if model.name != "SunPlanetWormGear":
        raise UserError(f"{fmu_path} holds {model.name}; the map needs SunPlanetWormGear.fmu")
    md = model.md
    vr = {v.name: v.valueReference for v in md.modelVariables}
    messages = []

    def log(env, instance, status, category, message):
        if status >= 3:
            messages.append(message.decode(errors="replace"))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(log)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(callbacks))

    def new_instance():
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=model.unzipdir,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="map")
        fmu.instantiate(callbacks=callbacks, loggingOn=False)
        return fmu

    fmu = new_instance()
    eta_WG = np.full((k.size, lam_deg.size), np.nan)
    eta_GW = np.full_like(eta_WG, np.nan)
    drives = np.zeros(eta_WG.shape, dtype=bool)
    rejections = []
    int_vrs = [vr["frictionModel"], vr["frictionParameterization"]]
    real_vrs = [vr["alpha"], vr["lambda"], vr["k"]]
    out_vrs = [vr["eta_WG_eff"], vr["eta_GW_eff"]]
    fresh = True
    try:
        for i, kk in enumerate(k):
            for j, lam in enumerate(lam_deg):
                if not fresh:
                    fmu.reset()
                fresh = False
                fmu.setInteger(int_vrs, [oracle.CONSTANT_EFFICIENCY, oracle.GEOMETRY])
                fmu.setReal(real_vrs, [math.radians(alpha_deg), math.radians(lam), float(kk)])
                fmu.setupExperiment(startTime=0.0)
                try:
                    fmu.enterInitializationMode()
                    fmu.exitInitializationMode()
                except FMICallException:
                    if len(rejections) < 3 and messages:
                        rejections.append(messages[0])
                    messages.clear()
                    try:
                        fmu.reset()
                        fresh = True
                    except FMICallException:
                        fmu.freeInstance()
                        fmu = new_instance()
                        fresh = True
                    continue
                eta_WG[i, j], eta_GW[i, j] = fmu.getReal(out_vrs)
                drives[i, j] = True
            if progress is not None:
                progress(lam_deg.size)
    finally:
        try:
            fmu.terminate()
        except Exception:
            pass
        fmu.freeInstance()
    return EfficiencyMap(alpha_deg, lam_deg, k, eta_WG, eta_GW, drives, "fmu", rejections)
