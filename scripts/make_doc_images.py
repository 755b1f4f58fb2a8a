#!/usr/bin/env python3
"""Draw every documentation image; tests/test_docs.py checks that the shipped ones are
what this script draws today.

Resources/Images/ (WormGear.mo's documentation):
    sign_convention.png   ports, positive directions and the kinematic relation
    efficiency.png        the mesh factor f(p) and the geometry efficiencies
docs/img/ (the guides): the runs of `wormgear` named in DOC_RUNS, on the built FMUs.

Usage:
    python scripts/make_doc_images.py [--out DIR] [--docs-out DIR] [--fmu-dir DIR]
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, FancyArrowPatch, Rectangle  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
from wormgear import oracle  # noqa: E402

IMAGE_DIR = ROOT / "Resources" / "Images"
DOCS_IMAGE_DIR = ROOT / "docs" / "img"
# docs/img/<image>: the wormgear command that draws it
DOC_RUNS = {
    "torsen-split-traction.png": ["simulate", "torsen-split-traction"],
    "worm-drive-self-locking.png": ["simulate", "worm-drive-self-locking"],
    "efficiency_map_alpha20.png": ["map", "efficiency", "--alpha", "20"],
    "bias_map_alpha20.png": ["map", "bias", "--alpha", "20"],
    "torsen-bias-study_sweep.png": ["sweep", "torsen-bias-study", "--jobs", "1", "--no-progress"],
}


def _curved_arrow(ax, center, radius, start_deg, end_deg, color):
    a0, a1 = np.radians(start_deg), np.radians(end_deg)
    p0 = (center[0] + radius * np.cos(a0), center[1] + radius * np.sin(a0))
    p1 = (center[0] + radius * np.cos(a1), center[1] + radius * np.sin(a1))
    ax.add_patch(FancyArrowPatch(p0, p1, connectionstyle="arc3,rad=0.45", arrowstyle="-|>",
                                 mutation_scale=14, color=color, lw=1.6))


def sign_convention(path: pathlib.Path) -> None:
    """Side view: the carrier and sun shafts lie on one axis in the image plane, so the sun
    wheel is seen edge-on; the worm's axis is normal to the page (crossed axes)."""
    fig, ax = plt.subplots(figsize=(8.0, 4.9), dpi=110)
    ax.set_xlim(0, 10)
    ax.set_ylim(-1.3, 6.4)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.plot([0.2, 9.8], [2.5, 2.5], color="0.3", lw=0.8, ls="-.")             # common axis
    ax.add_patch(Rectangle((0.4, 2.3), 2.6, 0.4, color="0.6"))                # carrier shaft
    ax.add_patch(Rectangle((3.0, 1.0), 0.25, 4.6, color="0.45"))              # carrier arm
    ax.add_patch(Rectangle((3.0, 5.4), 2.55, 0.2, color="0.45"))              # to the worm pin
    ax.add_patch(Rectangle((4.9, 0.9), 1.0, 3.2, facecolor="0.85", edgecolor="0.3", lw=1.5))
    for y in np.linspace(1.05, 3.85, 12):                                      # sun teeth
        ax.plot([4.9, 5.9], [y, y + 0.18], color="0.4", lw=0.8)
    ax.add_patch(Rectangle((5.9, 2.3), 3.6, 0.4, color="0.6"))                # sun shaft
    ax.add_patch(Circle((5.4, 4.6), 0.5, facecolor="0.75", edgecolor="0.3", lw=1.5))  # worm
    ax.add_patch(Circle((5.4, 4.6), 0.09, color="0.2"))
    ax.plot([5.4, 5.4], [4.6, 5.4], color="0.45", lw=3, solid_capstyle="butt")  # arm to pin
    # positive directions (right-hand rule about each axis)
    _curved_arrow(ax, (1.3, 2.5), 0.75, 200, 140, "tab:blue")
    ax.text(0.25, 3.55, "carrier C\n$\\varphi_C$, $\\tau_C$", color="tab:blue", fontsize=10)
    _curved_arrow(ax, (8.6, 2.5), 0.75, 200, 140, "tab:red")
    ax.text(7.55, 3.55, "sun S\n$\\varphi_S$, $\\tau_S$", color="tab:red", fontsize=10)
    ax.add_patch(FancyArrowPatch((6.1, 4.35), (5.65, 5.25), connectionstyle="arc3,rad=0.6",
                                 arrowstyle="-|>", mutation_scale=14, color="tab:green", lw=1.6))
    ax.text(6.35, 4.85, "worm P (relative to C): $\\varphi_P$, $\\tau_P$\n"
            "its axis is normal to the page,\nacross the sun's axis", color="tab:green",
            fontsize=9.5, va="center")
    ax.text(5.6, 0.45, "heatPort: T, $Q_{flow}$ > 0 into the gear", color="tab:orange", fontsize=9)
    ax.plot([5.4, 5.4], [0.4, 0.9], color="tab:orange", lw=3)
    ax.text(0.3, -0.45, "$\\omega_S - \\omega_C = \\omega_P / R_{WG}$,   "
            "$R_{WG} = +R$ right-hand, $-R$ left-hand", fontsize=10)
    ax.text(0.3, -1.05, "every $\\tau$ acts on the gear from outside; power in = $\\tau\\,\\omega$",
            fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def efficiency(path: pathlib.Path) -> None:
    fig, (left, right) = plt.subplots(1, 2, figsize=(9.0, 3.8), dpi=110)
    x = np.linspace(-2.0, 2.0, 801)      # p/p_th
    for eta_WG, eta_GW, color in ((0.9, 0.7, "tab:blue"), (0.75, 0.5, "tab:green"),
                                  (0.45, -0.2, "tab:red")):
        f = oracle.mesh_factor(x, eta_WG, eta_GW, 1.0)
        left.plot(x, f, color=color, label=f"$\\eta_{{WG}}$={eta_WG}, $\\eta_{{GW}}$={eta_GW}")
        left.axhline(1 / eta_WG, color=color, ls=":", lw=0.8)
        left.axhline(eta_GW, color=color, ls=":", lw=0.8)
    left.axhline(0.0, color="0.5", lw=0.6)
    left.set_xlabel("mesh power $p/p_{th}$")
    left.set_ylabel("mesh factor $f$")
    left.set_title("$R_{WG}\\tau_{Pm} = -\\tau_{Sm} f$, $f(0) = 1$", fontsize=10)
    left.legend(fontsize=8, loc="upper left")
    lam = np.radians(np.linspace(1.0, 45.0, 400))
    for k, ls in ((0.05, "-"), (0.1, "--")):
        eta_WG, eta_GW = oracle.geometry_efficiencies(np.radians(20.0), lam, k)
        right.plot(np.degrees(lam), eta_WG, "tab:blue", ls=ls, label=f"$\\eta_{{WG}}$, k={k}")
        right.plot(np.degrees(lam), eta_GW, "tab:red", ls=ls, label=f"$\\eta_{{GW}}$, k={k}")
    right.axhspan(-1.0, 0.0, color="tab:red", alpha=0.08)
    right.text(13, -0.2, "self-locking: $\\eta_{GW} \\leq 0$", fontsize=9, color="tab:red")
    right.set_ylim(-1.0, 1.0)
    right.set_xlabel("lead angle $\\lambda$ [deg] ($\\alpha$ = 20 deg)")
    right.set_ylabel("efficiency")
    right.set_title("efficiencies from geometry and friction", fontsize=10)
    right.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def doc_runs(out: pathlib.Path, fmu_dir: pathlib.Path | None) -> list[pathlib.Path]:
    """Run each command of DOC_RUNS into a scratch folder and keep its image."""
    import shutil
    import tempfile
    from wormgear import cli
    out.mkdir(parents=True, exist_ok=True)
    written = []
    with tempfile.TemporaryDirectory() as scratch:
        for image, argv in DOC_RUNS.items():
            extra = ["--out", scratch] + (["--fmu-dir", str(fmu_dir)] if fmu_dir else [])
            if cli.main(argv + extra) != 0:
                raise SystemExit(f"wormgear {' '.join(argv)} failed")
            shutil.copy(pathlib.Path(scratch) / image, out / image)
            written.append(out / image)
    return written


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=pathlib.Path, default=IMAGE_DIR,
                        help="folder for the drawings (default: Resources/Images)")
    parser.add_argument("--docs-out", type=pathlib.Path, default=DOCS_IMAGE_DIR,
                        help="folder for the images of runs (default: docs/img)")
    parser.add_argument("--fmu-dir", type=pathlib.Path, help="the built FMUs (default: wormgear's)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for name, draw in (("sign_convention.png", sign_convention), ("efficiency.png", efficiency)):
        draw(args.out / name)
        print(args.out / name)
    for path in doc_runs(args.docs_out, args.fmu_dir):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
