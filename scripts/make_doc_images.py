#!/usr/bin/env python3
"""Draw the documentation images of WormGear.mo into Resources/Images/:

    sign_convention.png   ports, positive directions and the kinematic relation
    efficiency.png        the mesh factor f(p) and the geometry efficiencies

Usage:
    python scripts/make_doc_images.py [--out DIR]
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


def _curved_arrow(ax, center, radius, start_deg, end_deg, color):
    a0, a1 = np.radians(start_deg), np.radians(end_deg)
    p0 = (center[0] + radius * np.cos(a0), center[1] + radius * np.sin(a0))
    p1 = (center[0] + radius * np.cos(a1), center[1] + radius * np.sin(a1))
    ax.add_patch(FancyArrowPatch(p0, p1, connectionstyle="arc3,rad=0.45", arrowstyle="-|>",
                                 mutation_scale=14, color=color, lw=1.6))


def sign_convention(path: pathlib.Path) -> None:
    fig, ax = plt.subplots(figsize=(8.0, 4.6), dpi=110)
    ax.set_xlim(0, 10)
    ax.set_ylim(-1.3, 6)
    ax.set_aspect("equal")
    ax.axis("off")
    # carrier shaft (left), sun wheel and shaft (right), worm on top of the wheel
    ax.add_patch(Rectangle((0.4, 2.3), 2.6, 0.4, color="0.6"))
    ax.add_patch(Rectangle((3.0, 1.2), 0.25, 2.6, color="0.45"))          # carrier arm
    ax.add_patch(Circle((5.4, 2.5), 1.5, facecolor="0.85", edgecolor="0.3", lw=1.5))
    ax.add_patch(Rectangle((6.9, 2.3), 2.6, 0.4, color="0.6"))
    ax.add_patch(Rectangle((3.9, 4.0), 3.0, 0.7, facecolor="0.75", edgecolor="0.3"))
    for x in np.linspace(4.05, 6.6, 9):
        ax.plot([x, x + 0.25], [4.0, 4.7], color="0.3", lw=1)
    ax.add_patch(Rectangle((3.0, 4.2), 0.9, 0.3, color="0.6"))            # worm shaft on the arm
    ax.plot([3.125, 3.125], [3.8, 4.2], color="0.45", lw=4)
    # positive directions
    _curved_arrow(ax, (1.3, 2.5), 0.75, 200, 140, "tab:blue")
    ax.text(0.25, 3.55, "carrier C\n$\\varphi_C$, $\\tau_C$", color="tab:blue", fontsize=10)
    _curved_arrow(ax, (8.6, 2.5), 0.75, 200, 140, "tab:red")
    ax.text(7.55, 3.55, "sun S\n$\\varphi_S$, $\\tau_S$", color="tab:red", fontsize=10)
    _curved_arrow(ax, (3.45, 4.35), 0.6, 250, 190, "tab:green")
    ax.text(3.2, 5.15, "worm P (relative to C): $\\varphi_P$, $\\tau_P$", color="tab:green", fontsize=10)
    ax.text(5.6, 0.55, "heatPort: T, $Q_{flow}$ > 0 into the gear", color="tab:orange", fontsize=9)
    ax.plot([5.4, 5.4], [0.5, 1.0], color="tab:orange", lw=3)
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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=pathlib.Path, default=IMAGE_DIR, help="output directory")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for name, draw in (("sign_convention.png", sign_convention), ("efficiency.png", efficiency)):
        draw(args.out / name)
        print(args.out / name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
