"""Figures: time histories of a scenario run, efficiency and bias-ratio maps, sweeps.

matplotlib with the Agg backend (files only, no window), imported lazily so that the
command line starts fast.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _degC(x):
    return x - 273.15


def _kW(x):
    return x / 1e3


def _slip_speed(d):
    return d["w_L"] - d["w_R"]


def _bias_theory(d):
    prod = d["eta_WG_eff"] * d["eta_GW_eff"]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(prod > 0, 1.0 / prod, np.nan)


# A panel: (title, ylabel, lines, twin ylabel or None, twin lines); a line is
# (variable or callable of the data, label, matplotlib format, transform or None).
LAYOUTS = {
    "TorsenT1": [
        ("Axle and case speeds", "speed [rad/s]",
         [("w_L", "left axle", "C0-", None), ("w_R", "right axle", "C1-", None),
          ("w_C", "case", "k--", None), (_slip_speed, "slip w_L - w_R", "C2-.", None)], None, []),
        ("Torques", "torque [N.m]",
         [("tau_axle_L", "to left axle", "C0-", None), ("tau_axle_R", "to right axle", "C1-", None),
          ("tau_case_drive", "case drive", "k--", None),
          ("tau_left", "road load left", "C0:", None), ("tau_right", "road load right", "C1:", None)],
         None, []),
        ("Torque bias ratio", "T_slow / T_fast [-]",
         [("bias_ratio", "bias ratio (FMU)", "C2-", None),
          (_bias_theory, "1/(eta_WG*eta_GW)", "k:", None)], None, []),
        ("Losses and temperature", "loss power [kW]",
         [("P_loss", "loss power", "C3-", _kW)], "temperature [degC]",
         [("T", "temperature", "C4-", _degC)]),
    ],
    "WormDrive": [
        ("Sun speed", "speed [rad/s]", [("w_S", "sun w_S", "C0-", None)], None, []),
        ("Worm speed", "speed [rad/s]", [("w_P", "worm w_P", "C1-", None)], None, []),
        ("Torques at the sun", "torque [N.m]",
         [("tau_sun", "applied to sun", "C0:", None), ("tau_S", "sun flange tau_S", "C0-", None)],
         None, []),
        ("Torques at the worm", "torque [N.m]",
         [("tau_worm", "applied to worm", "C1:", None), ("tau_P", "worm flange tau_P", "C1-", None)],
         None, []),
        ("Power", "power [W]",
         [("p_mesh", "mesh power p (> 0: worm drives)", "C2-", None),
          ("P_loss", "loss power", "C3-", None)], None, []),
        ("Efficiency and temperature", "[-]",
         [("f_mesh", "mesh factor f", "C5-", None), ("eta_WG_eff", "eta_WG", "C0:", None),
          ("eta_GW_eff", "eta_GW", "C1:", None)], "temperature [degC]",
         [("T", "temperature", "C4-", _degC)]),
    ],
    "SunPlanetWormGear": [
        ("Carrier and sun speeds", "speed [rad/s]",
         [("w_C", "carrier w_C", "k--", None), ("w_S", "sun w_S", "C0-", None)], None, []),
        ("Worm speed (relative to the carrier)", "speed [rad/s]",
         [("w_P", "worm w_P", "C1-", None)], None, []),
        ("Torques at the sun and carrier", "torque [N.m]",
         [("tau_S", "sun tau_S", "C0-", None), ("tau_C", "carrier tau_C", "k--", None)], None, []),
        ("Torque at the worm", "torque [N.m]", [("tau_P", "worm tau_P", "C1-", None)], None, []),
        ("Power", "power [W]",
         [("p_mesh", "mesh power p (> 0: worm drives)", "C2-", None),
          ("P_loss", "loss power", "C3-", None)], None, []),
        ("Efficiency and temperature", "[-]",
         [("f_mesh", "mesh factor f", "C5-", None), ("eta_WG_eff", "eta_WG", "C0:", None),
          ("eta_GW_eff", "eta_GW", "C1:", None)], "temperature [degC]",
         [("T", "temperature", "C4-", _degC)]),
    ],
}


def _series(d, names, var, transform):
    if callable(var):
        try:
            y = var(d)
        except (KeyError, ValueError):
            return None
    elif var in names:
        y = d[var]
    else:
        return None
    return transform(y) if transform else y


def _generic_layout(names):
    """Up to eight recorded variables, two per panel, for FMUs we have no layout for."""
    chosen = [n for n in names if n != "time"][:8]
    return [(", ".join(chosen[i:i + 2]), "", [(n, n, f"C{j}-", None) for j, n in enumerate(chosen[i:i + 2])],
             None, []) for i in range(0, len(chosen), 2)]


def variables_layout(result, variables: list[str]):
    """One panel per item the user asked for (--plot), in the order given; an item
    A+B draws A and B on one panel."""
    from .errors import UserError
    panels = [[v.strip() for v in item.split("+") if v.strip()] for item in variables]
    unknown = [v for panel in panels for v in panel if v not in result.names]
    if unknown or not variables or not all(panels):
        recorded = ", ".join(n for n in result.names if n != "time")
        raise UserError(f"--plot {','.join(variables)}: "
                        + (f"{', '.join(unknown)} not recorded in this run; " if unknown else "")
                        + f"choose from {recorded} (A+B: both on one panel)")
    layout = []
    for panel in panels:
        units = sorted({result.units.get(v) or "-" for v in panel})
        layout.append((", ".join(panel), f"{', '.join(panel)} [{', '.join(units)}]" if len(panel) > 1
                       else f"{panel[0]} [{units[0]}]",
                       [(v, v, f"C{j % 10}-", None) for j, v in enumerate(panel)], None, []))
    return layout


def plot_result(result, path: Path, title: str | None = None,
                variables: list[str] | None = None) -> Path:
    """Time histories of a run into a PNG: the model's panels (speeds, torques, power,
    efficiency and heat), or one panel per variable of `variables`."""
    plt = _plt()
    fig = result_figure(result, title, variables)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def result_figure(result, title: str | None = None, variables: list[str] | None = None):
    """The matplotlib figure plot_result saves."""
    plt = _plt()
    d, names = result.data, set(result.names)
    if variables:
        layout = variables_layout(result, variables)
    else:
        layout = LAYOUTS.get(result.model) or _generic_layout(result.names)
    ncols = 1 if len(layout) == 1 else 2
    nrows = max(1, math.ceil(len(layout) / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(12, 3.6 * nrows + 0.6), sharex=True, squeeze=False)
    t = d["time"]
    for ax, (ptitle, ylabel, lines, twin_label, twin_lines) in zip(axes.flat, layout):
        handles = []
        for var, label, fmt, transform in lines:
            y = _series(d, names, var, transform)
            if y is not None:
                handles += ax.plot(t, y, fmt, lw=1.6, label=label)
        ax2 = None
        for var, label, fmt, transform in twin_lines:
            y = _series(d, names, var, transform)
            if y is None or (var == "T" and np.ptp(y) == 0.0):  # no thermal model
                continue
            ax2 = ax2 or ax.twinx()
            handles += ax2.plot(t, y, fmt, lw=1.6, label=label)
        if ax2 is not None:
            ax2.set_ylabel(twin_label)
            _pad_flat(ax2)
        elif twin_lines and ptitle.endswith(" and temperature"):
            ptitle = ptitle[:-len(" and temperature")] + " (constant temperature)"
        if result.model == "TorsenT1" and ptitle.startswith("Torque bias") and "p_mesh_L" in names:
            from .scenarios import _slipping, bias_prediction
            b = bias_prediction(result)
            if b is not None and result.parameter("mu_SC", 0.0) + result.parameter("mu_WC", 0.0) > 0:
                y = np.full(t.shape, np.nan)
                y[_slipping(result) & (d["eta_WG_eff"] * d["eta_GW_eff"] > 0)] = b["predicted"]
                handles += ax.plot(t, y, "C3--", lw=1.2,
                                   label="theory with bearing losses (while slipping)")
            handles += _shade_slip(ax, result)
            if np.nanmin(d["bias_ratio"]) >= 0:
                ax.set_ylim(bottom=0)
        ax.set_title(ptitle, fontsize=10, loc="left")
        ax.set_ylabel(ylabel)
        _pad_flat(ax)
        ax.grid(True, alpha=0.3)
        if handles:  # on the upper axes, so that no curve of a twin axis hides it
            (ax2 or ax).legend(handles=handles, loc="best", fontsize=8, framealpha=0.9)
    _label_time_axes(axes, len(layout))
    s = result.scenario
    fig.suptitle(title or f"{s.name}  ({result.model}.fmu, {s.fmi_type})", fontsize=12)
    fig.tight_layout()
    return fig


def plot_overlay(runs: list, variables: list[str], path: Path) -> Path:
    """Several runs, one panel per variable: runs = [(path, read_csv table), ...]."""
    plt = _plt()
    ncols = 1 if len(variables) == 1 else 2
    nrows = math.ceil(len(variables) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(12 if ncols == 2 else 7, 3.4 * nrows + 0.6),
                             sharex=True, squeeze=False)
    for ax, var in zip(axes.flat, variables):
        for i, (run_path, table) in enumerate(runs):
            changed = table.get("metadata", {}).get("overrides")
            label = Path(run_path).parent.name + "/" + Path(run_path).stem
            ax.plot(table["time"], table[var], f"C{i % 10}-", lw=1.5,
                    label=label + (f" ({changed})" if changed else ""))
        unit = next((t["units"].get(var) for _, t in runs if t.get("units", {}).get(var)), "")
        ax.set_title(var, fontsize=10, loc="left")
        ax.set_ylabel(f"{var} [{unit}]" if unit else var)
        ax.grid(True, alpha=0.3)
        _pad_flat(ax)
        ax.legend(fontsize=8, loc="best", framealpha=0.9)
    _label_time_axes(axes, len(variables))
    fig.suptitle(f"{len(runs)} run(s)", fontsize=12)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _label_time_axes(axes, used: int) -> None:
    """Hide the unused panels of a grid and label time on the lowest panel of each column."""
    nrows, ncols = axes.shape
    for i, ax in enumerate(axes.flat):
        if i >= used:
            ax.set_visible(False)
    for c in range(ncols):
        rows = [r for r in range(nrows) if r * ncols + c < used]
        if rows:
            ax = axes[rows[-1], c]
            ax.xaxis.set_tick_params(labelbottom=True)
            ax.set_xlabel("time [s]")


def _pad_flat(ax):
    """Give constant curves some room instead of a plot full of round-off."""
    lo, hi = ax.get_ylim()
    span, mid = hi - lo, 0.5 * (hi + lo)
    if span < 1e-9 * max(1.0, abs(mid)):
        pad = max(1e-3, 0.05 * abs(mid))
        ax.set_ylim(mid - pad, mid + pad)


def _shade_slip(ax, result):
    from .scenarios import _slipping
    slip = _slipping(result)
    t = result.data["time"]
    if not slip.any():
        return []
    locking = "locked" in result.names and np.any(result.data["locked"])
    label = ("slipping" if locking else "slipping (both |p_mesh| > 5 p_th)" if "slipping" in result.names
             else "slipping (|p_mesh| > 20 p_th)")
    return [ax.fill_between(t, 0, 1, where=slip, transform=ax.get_xaxis_transform(),
                            color="C2", alpha=0.10, lw=0, label=label)]


# --------------------------------------------------------------------------- maps

def _mark_locking(ax, X, Y, m, lock_label, boundary_color, boundary_label):
    """Hatch the self-locking and rejected regions of a map, draw the eta_GW = 0 boundary;
    return the legend handles."""
    from matplotlib.lines import Line2D
    handles = [_lock_hatch(ax, X, Y, m.self_locking, lock_label)]
    if np.any(~m.worm_drives):
        handles.append(_lock_hatch(ax, X, Y, ~m.worm_drives, "worm cannot drive (rejected)",
                                   color="darkred", hatch="xx"))
    boundary = np.ma.masked_invalid(m.eta_GW)
    if boundary.count() and boundary.min() <= 0 <= boundary.max():
        ax.contour(X, Y, boundary, levels=[0.0], colors=boundary_color, linewidths=2.2)
    handles.append(Line2D([], [], color=boundary_color, lw=2.2, label=boundary_label))
    return handles


def _lock_hatch(ax, X, Y, mask, label, color="0.25", hatch="///"):
    """Hatch the cells where mask is true and return a legend proxy."""
    from matplotlib.patches import Patch
    if np.any(mask):
        ax.contourf(X, Y, mask.astype(float), levels=[0.5, 1.5], colors="none",
                    hatches=[hatch], extend="neither")
        # contourf draws hatches in the edge colour of the collection
        for coll in ax.collections[-1:]:
            try:
                coll.set_edgecolor(color)
                coll.set_linewidth(0.0)
            except AttributeError:
                pass
    return Patch(facecolor="white", edgecolor=color, hatch=hatch, label=label)


def plot_efficiency_map(m, path: Path) -> Path:
    """eta_WG and eta_GW over lead angle x friction coefficient, self-locking marked."""
    plt = _plt()
    X, Y = np.meshgrid(m.lam_deg, m.k)
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2), sharey=True)
    specs = [("eta_WG: worm drives the sun", m.eta_WG, "viridis", (0.0, 1.0)),
             ("eta_GW: sun drives the worm", m.eta_GW, "RdYlBu", (-1.0, 1.0))]
    for ax, (title, Z, cmap, (vmin, vmax)) in zip(axes, specs):
        shown = np.ma.masked_invalid(Z)
        mesh = ax.pcolormesh(X, Y, shown, cmap=cmap, vmin=vmin, vmax=vmax, shading="auto")
        cb = fig.colorbar(mesh, ax=ax, pad=0.02)
        cb.set_label(title.split(":")[0])
        finite = np.ma.masked_invalid(Z)
        levels = [0.2, 0.4, 0.6, 0.8, 0.9] if vmin == 0 else [-0.6, -0.4, -0.2, 0.2, 0.4, 0.6, 0.8]
        cs = ax.contour(X, Y, finite, levels=levels, colors="k", linewidths=0.6, alpha=0.6)
        ax.clabel(cs, fontsize=7, fmt="%.1f")
        handles = _mark_locking(ax, X, Y, m, "self-locking (eta_GW <= 0)", "k",
                                "boundary k = cos(alpha) tan(lambda)")
        ax.set_title(title, fontsize=11)
        ax.set_xlabel("lead angle lambda [deg]")
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2,
                  fontsize=8, frameon=False)
    axes[0].set_ylabel("friction coefficient k [-]")
    fig.suptitle(f"Worm-gear efficiencies at pressure angle alpha = {m.alpha_deg:g} deg; "
                 f"computed by {m.engine_label}", fontsize=12)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_bias_map(m, path: Path, tbr_max: float = 20.0) -> Path:
    """Torsen torque bias ratio 1/(eta_WG*eta_GW) over lead angle x friction coefficient."""
    plt = _plt()
    from matplotlib.colors import LogNorm
    X, Y = np.meshgrid(m.lam_deg, m.k)
    tbr = np.where(m.self_locking | ~m.worm_drives, np.nan, m.bias_ratio)
    fig, ax = plt.subplots(figsize=(9, 6))
    mesh = ax.pcolormesh(X, Y, np.ma.masked_invalid(np.clip(tbr, 1.0, tbr_max)), cmap="magma_r",
                         norm=LogNorm(vmin=1.0, vmax=tbr_max), shading="auto")
    cb = fig.colorbar(mesh, ax=ax, pad=0.02)
    cb.set_label("torque bias ratio T_slow/T_fast [-]")
    ticks = [t for t in (1, 1.5, 2, 3, 4, 5, 7, 10, 15, 20) if t <= tbr_max]
    cb.set_ticks(ticks)
    cb.set_ticklabels([f"{t:g}" for t in ticks])
    levels = [t for t in (1.5, 2, 2.5, 3, 4, 5, 7, 10) if t < tbr_max]
    cs = ax.contour(X, Y, np.ma.masked_invalid(tbr), levels=levels,
                    colors="k", linewidths=0.7, alpha=0.7)
    ax.clabel(cs, fontsize=8, fmt="%g")
    handles = _mark_locking(ax, X, Y, m, "locks: eta_GW <= 0, no differential action", "C0",
                            "self-locking boundary k = cos(alpha) tan(lambda)")
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2,
                  fontsize=8, frameon=False)
    ax.set_xlabel("lead angle lambda [deg]")
    ax.set_ylabel("friction coefficient k [-]")
    ax.set_title(f"Torsen T-1 torque bias ratio while slipping, alpha = {m.alpha_deg:g} deg\n"
                 f"TBR = 1/(eta_WG*eta_GW), efficiencies computed by {m.engine_label}", fontsize=11)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# --------------------------------------------------------------------------- sweeps

def _labelled(name: str, units: dict) -> str:
    unit = units.get(name)
    return f"{name} [{unit}]" if unit else name


def plot_sweep(rows: list[dict], parameters: list[str], metric: str, path: Path,
               title: str, kind: str = "random", units: dict | None = None,
               theory: tuple[str, str] | None = None) -> Path:
    """The metric against the swept parameters. A grid of one or two axes: one curve per
    value of the second axis; otherwise one scatter panel per parameter (colour: the next).
    units labels the axes ({column: unit}); theory = (column, label) draws a column of
    the same rows that the metric is to be read against (e.g. 1/(eta_WG*eta_GW))."""
    plt = _plt()
    units = units or {}
    ok = [r for r in rows if r.get("status") == "ok" and metric in r]
    has_theory = theory is not None and all(theory[0] in r for r in ok)
    y_all = np.array([r[metric] for r in ok], dtype=float)
    if kind == "grid" and len(parameters) <= 2:
        fig, ax = plt.subplots(figsize=(7.5, 4.8))
        p = parameters[0]
        groups = sorted({r[parameters[1]] for r in ok}) if len(parameters) == 2 else [None]
        cmap = plt.get_cmap("viridis")
        for gi, g in enumerate(groups):
            sel = [r for r in ok if g is None or r[parameters[1]] == g]
            x = np.array([r[p] for r in sel], dtype=float)
            y = np.array([r[metric] for r in sel], dtype=float)
            order = np.argsort(x)
            color = cmap(gi / max(1, len(groups) - 1)) if g is not None else "C0"
            ax.plot(x[order], y[order], "o-", color=color, ms=5,
                    label=metric if g is None else f"{parameters[1]} = {g:g}")
            if has_theory:
                th = np.array([r[theory[0]] for r in sel], dtype=float)
                ax.plot(x[order], th[order], "k:", lw=1.8, zorder=3,     # on top: it may coincide
                        label=theory[1] if gi == 0 else None)
        ax.set_xlabel(_labelled(p, units))
        ax.set_ylabel(_labelled(metric, units))
        ax.grid(True, alpha=0.3)
        if len(groups) > 1 or has_theory:
            ax.legend(fontsize=8)
    else:
        n = max(1, min(len(parameters), 3))
        fig, axes = plt.subplots(1, n, figsize=(5.2 * n, 4.2), squeeze=False, sharey=True)
        for i, (ax, p) in enumerate(zip(axes[0], parameters[:n])):
            x = np.array([r[p] for r in ok], dtype=float)
            other = parameters[(i + 1) % len(parameters)] if len(parameters) > 1 else None
            if other is not None:
                c = np.array([r[other] for r in ok], dtype=float)
                sc = ax.scatter(x, y_all, c=c, cmap="viridis", s=28, edgecolor="k", linewidth=0.3)
                fig.colorbar(sc, ax=ax, pad=0.02).set_label(other)
            else:
                ax.scatter(x, y_all, s=28, edgecolor="k", linewidth=0.3, label=metric)
            if has_theory:
                th = np.array([r[theory[0]] for r in ok], dtype=float)
                ax.scatter(x, th, marker="_", s=60, color="k", label=theory[1])
                ax.legend(fontsize=8)
            ax.set_xlabel(_labelled(p, units))
            ax.grid(True, alpha=0.3)
        axes[0, 0].set_ylabel(_labelled(metric, units))
    failed = len(rows) - len(ok)
    fig.suptitle(title + (f"   ({failed} run(s) failed, not shown)" if failed else ""), fontsize=11)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
