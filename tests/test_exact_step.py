"""The exact co-simulation step of the WormDrive (model_exact_step in
fmu/models/WormDrive/model.c): where the smooth law is saturated over a whole step, the
drive is a linear ODE with constant coefficients and the step is its closed-form solution.

Checked on the model itself (its sources compiled into a small library, called through
ctypes), against an independent reference: the model's own derivatives integrated by
scipy's DOP853 at rtol 1e-13, over random parameters, states, inputs and step sizes:
  - where the hook takes the step, its end state agrees with the reference to round-off,
    and the mesh power stays on the saturated branch all along the reference trajectory;
  - it declines (returns 0, the model data untouched) inside the law's transition band,
    with temperature-dependent friction, and where the power leaves the branch within
    the step (a reversal, or a dip through the band between two saturated ends).
"""
from __future__ import annotations

import ctypes
import math
import os
import shutil
import subprocess

import numpy as np
import pytest

from wormgear import fmubuild

scipy_integrate = pytest.importorskip("scipy.integrate")

STATES = ("phi_S", "w_S", "T", "E_loss", "E_heat", "W_in")
NOMINAL = {"phi_S": 1.0, "w_S": 0.1, "T": 300.0, "E_loss": 1000.0, "E_heat": 1000.0,
           "W_in": 1000.0}
SATURATED_U = 20.0   # |4*p/p_th| beyond which the law is at its limit (model.c)

HARNESS_C = r"""
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include "model_data.c"
#include "model.c"
#include "wormgear_physics.c"

struct ModelEnv { int errors; };

void model_error(ModelEnv *env, const char *format, ...)
{
    (void)format;
    if (env) env->errors++;
}

void model_info(ModelEnv *env, const char *format, ...)
{
    (void)env, (void)format;
}

static ModelEnv env;
static ModelData m;

static const VariableInfo *find(const char *name)
{
    int i;
    for (i = 0; i < (int)N_VARIABLES; i++) {
        if (strcmp(MODEL_VARIABLES[i].name, name) == 0) return &MODEL_VARIABLES[i];
    }
    return NULL;
}

void h_reset(void) { memset(&m, 0, sizeof(m)); model_set_start_values(&m); env.errors = 0; }

int h_set(const char *name, double value)
{
    const VariableInfo *v = find(name);
    if (v == NULL) return 1;
    if (v->type == VT_REAL) memcpy((char *)&m + v->offset, &value, sizeof(double));
    else { int x = (int)value; memcpy((char *)&m + v->offset, &x, sizeof(int)); }
    return 0;
}

double h_get(const char *name)
{
    const VariableInfo *v = find(name);
    double x;
    int i;
    if (v->type != VT_REAL) {
        memcpy(&i, (char *)&m + v->offset, sizeof(int));
        return i;
    }
    memcpy(&x, (char *)&m + v->offset, sizeof(double));
    return x;
}

int h_start(void)
{
    if (model_validate(&env, &m) != 0 || model_initialize(&env, &m) != 0) return 1;
    return model_evaluate(&env, &m);
}

void h_states(double x[]) { model_get_states(&m, x); }

int h_derivatives(const double x[], double dx[])
{
    model_set_states(&m, x);
    if (model_evaluate(&env, &m) != 0) return 1;
    model_get_derivatives(&m, dx);
    return 0;
}

/* the exact step from the current (evaluated) point; *unchanged: m as before when it declines */
int h_exact(double h, int *unchanged)
{
    ModelData before;
    int r;
    memcpy(&before, &m, sizeof(m));
    r = model_exact_step(&env, &m, h);
    *unchanged = memcmp(&before, &m, sizeof(m)) == 0;
    return r;
}
"""


@pytest.fixture(scope="module")
def drive(tmp_path_factory):
    """The WormDrive model, physics and generated data, compiled as FMUs are (-O2)."""
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        pytest.skip(f"no C compiler ({cc})")
    src = tmp_path_factory.mktemp("exact_step")
    fmubuild.write_sources(fmubuild.load_declaration("WormDrive"), src)
    (src / "harness.c").write_text(HARNESS_C)
    lib = src / "harness.so"
    subprocess.run([cc, "-std=c99", "-O2", "-fPIC", "-shared", "-I", str(src),
                    "-I", str(fmubuild.fmi_headers_dir()), str(src / "harness.c"), "-o", str(lib), "-lm"], check=True)
    h = ctypes.CDLL(str(lib))
    h.h_set.argtypes = [ctypes.c_char_p, ctypes.c_double]
    h.h_get.argtypes = [ctypes.c_char_p]
    h.h_get.restype = ctypes.c_double
    h.h_derivatives.argtypes = [ctypes.POINTER(ctypes.c_double)] * 2
    h.h_states.argtypes = [ctypes.POINTER(ctypes.c_double)]
    h.h_exact.argtypes = [ctypes.c_double, ctypes.POINTER(ctypes.c_int)]
    return h


class Drive:
    """One case on the compiled model: parameters, start values and inputs by name."""

    def __init__(self, lib, values: dict):
        self.lib = lib
        lib.h_reset()
        for name, value in values.items():
            assert lib.h_set(name.encode(), float(value)) == 0, name
        self.valid = lib.h_start() == 0

    def states(self) -> np.ndarray:
        x = (ctypes.c_double * 6)()
        self.lib.h_states(x)
        return np.array(x[:])

    def get(self, name: str) -> float:
        return self.lib.h_get(name.encode())

    def derivatives(self, x) -> np.ndarray:
        xs = (ctypes.c_double * 6)(*x)
        dx = (ctypes.c_double * 6)()
        assert self.lib.h_derivatives(xs, dx) == 0
        return np.array(dx[:])

    def exact(self, h: float) -> tuple[int, bool]:
        unchanged = ctypes.c_int()
        r = self.lib.h_exact(h, ctypes.byref(unchanged))
        return r, bool(unchanged.value)

    def reference(self, x0, h: float, samples: int = 0):
        """The states after h (DOP853 at rtol 1e-13) and, with samples, the mesh power p
        at that many points along the way."""
        sol = scipy_integrate.solve_ivp(lambda t, x: self.derivatives(x), (0.0, h), x0,
                                        method="DOP853", rtol=1e-13,
                                        atol=1e-13 * np.array([NOMINAL[s] for s in STATES]),
                                        dense_output=samples > 0)
        assert sol.success, sol.message
        powers = []
        for t in np.linspace(0.0, h, samples):
            self.derivatives(sol.sol(t))
            powers.append(self.get("p_mesh"))
        return sol.y[:, -1], np.array(powers)


def random_case(rng) -> dict:
    """Random well-posed WormDrive parameters, state and inputs."""
    geometry = rng.random() < 0.25
    case = {
        "ratio": float(rng.choice([1.5, 4.0, 25.0, 60.0])),
        "threadType": int(rng.integers(1, 3)),
        "frictionModel": 1 if rng.random() < 0.1 else 2,
        "frictionParameterization": 1 if geometry else 2,
        "eta_WG": rng.uniform(0.5, 1.0),
        "eta_GW": rng.uniform(-0.5, 1.0),
        "lambda": math.radians(rng.uniform(3.0, 30.0)),
        "k": rng.uniform(0.01, 0.1),
        "p_th": 10.0 ** rng.uniform(-3, 1),
        "mu_WC": 0.0 if rng.random() < 0.3 else 10.0 ** rng.uniform(-5, -2),
        "mu_SC": 0.0 if rng.random() < 0.3 else 10.0 ** rng.uniform(-3, 0),
        "J_P": 10.0 ** rng.uniform(-3, -1),
        "J_S": 10.0 ** rng.uniform(-2, 0.5),
        "w_S_start": rng.uniform(-50.0, 50.0),
        "phi_S_start": rng.uniform(-10.0, 10.0),
        "tau_worm": rng.uniform(-5.0, 5.0),
        "tau_sun": rng.uniform(-50.0, 50.0),
    }
    return case


def assert_agrees(x, ref, x0):
    for i, name in enumerate(STATES):
        scale = max(abs(ref[i]), abs(ref[i] - x0[i]), 1e-3 * NOMINAL[name])
        assert abs(x[i] - ref[i]) <= 1e-12 * scale, \
            f"{name}: exact {x[i]!r}, reference {ref[i]!r} (start {x0[i]!r})"


def test_exact_step_agrees_with_the_integrator(drive):
    rng = np.random.default_rng(20)
    taken = declined = 0
    for _ in range(400):
        case = random_case(rng)
        d = Drive(drive, case)
        if not d.valid:
            continue
        h = 10.0 ** rng.uniform(-4, 0.5)
        x0 = d.states()
        r, unchanged = d.exact(h)
        if r == 0:
            assert unchanged
            declined += 1
            continue
        taken += 1
        x = d.states()
        ref, powers = d.reference(x0, h, samples=50)
        assert_agrees(x, ref, x0)
        # the power never left the saturated branch on the way (the limit law: its branch,
        # or held, where nothing moves)
        u = 4.0 * powers / case["p_th"]
        if d.get("limit_law"):
            assert len(set(np.sign(powers))) == 1
        elif case["frictionModel"] == 2:
            assert np.all(np.abs(u) >= SATURATED_U * (1 - 1e-9)) and len(set(np.sign(u))) == 1
    # both outcomes occur, the closed form often: the test is not vacuous
    assert taken >= 100 and declined >= 20, (taken, declined)


def test_exact_step_ends_evaluated(drive):
    """The outputs after the exact step are those of a fresh evaluation at its end."""
    case = dict(eta_WG=0.8, eta_GW=0.6, p_th=1.0, mu_WC=1e-4, mu_SC=0.02, tau_worm=1.0,
                tau_sun=-2.0, w_S_start=3.0)
    d = Drive(drive, case)
    assert d.exact(0.05) == (1, False)
    outputs = ("a_S", "tau_P", "tau_S", "tau_C", "P_loss", "p_mesh", "f_mesh", "E_kin",
               "w_P", "phi_P")
    after = {n: d.get(n) for n in outputs}
    d.derivatives(d.states())
    for n in outputs:
        assert after[n] == pytest.approx(d.get(n), rel=1e-14, abs=1e-14), n


@pytest.mark.parametrize("what", ["band", "thermal", "reversal"])
def test_exact_step_declines_outside_its_regime(drive, what):
    """Inside the transition band, with temperature-dependent friction, and where the
    power flow reverses within the step, the hook leaves the step to the integrator (and
    the model data as they were); the same start with a short step is taken."""
    case = dict(eta_WG=0.8, eta_GW=0.6, p_th=1.0, mu_WC=1e-4, mu_SC=0.02, tau_worm=0.0,
                tau_sun=-5.0, w_S_start=10.0)   # the sun brakes to rest in about 1 s
    short, long = 1e-3, 0.1
    if what == "band":
        case["p_th"] = 50.0        # |p| = 50 W: inside the band (4p/p_th = 4)
        short = long = 1e-3
    elif what == "thermal":
        case["frictionModel"] = 3
        short = long = 1e-3
    else:
        long = 2.0                 # the sun stops and turns back: p changes sign
    d = Drive(drive, case)
    assert d.valid
    x0 = d.states()
    assert d.exact(long) == (0, True)
    assert np.array_equal(d.states(), x0)
    r, _ = d.exact(short)
    assert r == (1 if what == "reversal" else 0)


def test_exact_step_declines_a_dip_through_the_band(drive):
    """Both ends saturated on the same branch, the band crossed twice in between: p is a
    quadratic in the speed, zero at w_S = 0 and at the speed w_x where the mesh torque
    vanishes. Here the sun, pulled forward from a backward start, passes 0 and w_x = 8 on
    its way to about 11 rad/s (worm drive at both ends, the sun driving in between): the
    interior extremum decides."""
    found = 0
    for w0 in np.linspace(-20.0, -2.0, 10):
        case = dict(eta_WG=0.8, eta_GW=0.6, p_th=0.01, mu_WC=0.0, mu_SC=2.0, J_S=1.0,
                    J_P=0.001, ratio=25.0, tau_worm=0.1, tau_sun=20.0, w_S_start=float(w0))
        for h in (2.0, 3.0, 4.0, 6.0):
            d = Drive(drive, case)
            x0 = d.states()
            _, powers = d.reference(x0, h, samples=200)
            d = Drive(drive, case)
            u = 4.0 * powers / case["p_th"]
            ends_on_one_branch = min(abs(u[0]), abs(u[-1])) >= 2 * SATURATED_U \
                and np.sign(u[0]) == np.sign(u[-1])
            if ends_on_one_branch and np.any(np.abs(u) < SATURATED_U):
                assert d.exact(h) == (0, True), (w0, h)
                found += 1
    assert found >= 5, found
