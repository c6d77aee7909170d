"""Figures of the shipped viscous data: the robot's viscous field beside the potential one, and the cylinder wake.

Run:  python scripts/cfd_figures.py [--speed 0.3] [--alpha 4 12]      (numpy + matplotlib only; no OpenFOAM needed)

Reads src/lateralline/data/joukowski_viscous_library.npz (scripts/cfd_joukowski_library.py) and, if present,
src/lateralline/data/cylinder_re100_openfoam.npz (scripts/cfd_cylinder_re100.py). The potential flow is the exact
Joukowski solution with the Kutta condition (Milne-Thomson; conventions of docs/physics notes: w = u - i v).
Writes docs/img/cfd_viscous_vs_potential.png and docs/img/cfd_cylinder_wake.png.
"""

from __future__ import annotations

import argparse
import io
import json
from pathlib import Path

import numpy as np

from lateralline.io.files import write_bytes

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "src" / "lateralline" / "data"


def potential(a, eps, speed, alpha_deg, z):
    """Exact potential flow (u, v) and Cp around the symmetric Joukowski foil at points z (NaN inside)."""
    al = np.deg2rad(alpha_deg)
    R, zc = a * (1 + eps), -eps * a
    s = np.sqrt(z * z - 4 * a * a + 0j)
    zeta = np.where(np.abs((z + s) / 2 - zc) >= np.abs((z - s) / 2 - zc), (z + s) / 2, (z - s) / 2)
    gam = 4 * np.pi * speed * R * np.sin(al)
    wz = speed * (np.exp(-1j * al) - R**2 * np.exp(1j * al) / (zeta - zc) ** 2) + 1j * gam / (2 * np.pi * (zeta - zc))
    w = wz / (1 - a * a / zeta**2)
    inside = np.abs(zeta - zc) < R * (1 - 1e-9)
    u, v = np.where(inside, np.nan, w.real), np.where(inside, np.nan, -w.imag)
    return u, v, 1 - (u * u + v * v) / speed**2


def surface_cp(a, eps, alpha_deg, theta):
    """Exact potential-flow Cp on the foil at circle-plane angles theta (0 = trailing edge)."""
    al = np.deg2rad(alpha_deg)
    R, zc = a * (1 + eps), -eps * a
    zeta = zc + R * np.exp(1j * theta)
    wz = np.exp(-1j * al) - R**2 * np.exp(1j * al) / (zeta - zc) ** 2 + 1j * 4 * np.pi * R * np.sin(al) / (2 * np.pi * (zeta - zc))
    with np.errstate(invalid="ignore", divide="ignore"):
        return 1 - np.abs(wz / (1 - a * a / zeta**2)) ** 2


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, default=0.3)
    ap.add_argument("--alpha", type=float, nargs="+", default=[4.0, 12.0])
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if (DATA / "joukowski_viscous_library.npz").is_file():
        foil_figure(plt, args)
    else:
        print("no joukowski_viscous_library.npz: run scripts/cfd_joukowski_library.py first")
    cylinder_figure(plt)


def foil_figure(plt, args):
    """Viscous beside potential flow for the shipped library."""
    z = np.load(DATA / "joukowski_viscous_library.npz", allow_pickle=False)
    meta = json.loads(str(z["meta"]))
    a, eps = meta["body"]["a_m"], meta["body"]["eps"]
    x, y = z["x"].astype(float), z["y"].astype(float)
    X, Y = np.meshgrid(x, y)
    n = len(args.alpha)
    fig, axs = plt.subplots(n, 3, figsize=(15, 3.8 * n), squeeze=False, gridspec_kw={"hspace": 0.55})
    for row, al in zip(axs, args.alpha):
        k = int(np.argmin(np.abs(z["speed"] - args.speed) + np.abs(z["alpha_deg"] - al)))
        q, alk = float(z["speed"][k]), float(z["alpha_deg"][k])
        uv, vv = z["u"][k].astype(float), z["v"][k].astype(float)
        up, vp, _ = potential(a, eps, q, alk, X + 1j * Y)
        for ax, (uu, vvv, title) in zip(row[:2], ((up, vp, "potential flow (exact, Kutta)"),
                                                  (uv, vv, "viscous: OpenFOAM k-$\\omega$ SST"))):
            sp = np.hypot(uu, vvv) / q
            im = ax.pcolormesh(x, y, sp, vmin=0, vmax=1.6, cmap="viridis", shading="auto")
            ax.streamplot(x, y, np.nan_to_num(uu), np.nan_to_num(vvv), density=0.9, color="w", linewidth=0.4, arrowsize=0.5)
            ax.fill(z["surface_x"], z["surface_y"], color="0.6")
            ax.set_aspect("equal")
            ax.set_title(f"{title}\nQ = {q:g} m/s, alpha = {alk:g} deg", fontsize=9)
        fig.colorbar(im, ax=row[:2], label="|U| / Q", shrink=0.9)
        th = z["surface_theta"].astype(float)
        cpp = surface_cp(a, eps, alk, th)
        xc = (z["surface_x"] - z["surface_x"].min()) / np.ptp(z["surface_x"])
        ok = np.abs(np.angle(np.exp(1j * th))) > 0.03
        row[2].plot(xc[ok], cpp[ok], "k-", lw=1, label="potential")
        row[2].plot(xc, z["surface_p"][k] / (0.5 * 1000.0 * q * q), "C0-", lw=1.3, label="viscous (RANS)")
        row[2].invert_yaxis()
        row[2].set_xlabel("x / c")
        row[2].set_ylabel("Cp")
        conv = "converged" if z["converged"][k] else "NOT converged: last iterate"
        row[2].set_title(f"CL viscous {z['cl'][k]:.3f} ({conv}), "
                         f"potential {8 * np.pi * a * (1 + eps) * np.sin(np.deg2rad(alk)) / meta['body']['chord_m']:.3f}",
                         fontsize=9)
        row[2].legend(fontsize=8)
        row[2].grid(alpha=0.3)
    out = ROOT / "docs" / "img" / "cfd_viscous_vs_potential.png"
    _save(fig, out)
    print(f"wrote {out}")


def _save(fig, out):
    """Render the PNG in memory, then write it atomically."""
    buf = io.BytesIO()
    fig.savefig(buf, dpi=100, bbox_inches="tight", format="png")
    write_bytes(out, buf.getvalue())


def cylinder_figure(plt):
    """Vorticity of one shipped snapshot and the force history."""
    cyl = DATA / "cylinder_re100_openfoam.npz"
    if cyl.is_file():
        c = np.load(cyl, allow_pickle=False)
        fig, axs = plt.subplots(1, 2, figsize=(13, 3.6))
        vort = np.gradient(c["v"][0], c["x"], axis=1) - np.gradient(c["u"][0], c["y"], axis=0)
        im = axs[0].pcolormesh(c["x"], c["y"], vort, cmap="RdBu_r", vmin=-3, vmax=3, shading="auto")
        axs[0].set_aspect("equal")
        axs[0].set_title(f"cylinder Re = 100, OpenFOAM: vorticity at t = {c['t'][0]:.1f} D/U")
        fig.colorbar(im, ax=axs[0], shrink=0.8)
        axs[1].plot(c["force_t"], c["cl"], lw=0.8, label="CL")
        axs[1].plot(c["force_t"], c["cd"], lw=0.8, label="CD")
        axs[1].set_xlabel("t U / D")
        axs[1].legend()
        axs[1].grid(alpha=0.3)
        out = ROOT / "docs" / "img" / "cfd_cylinder_wake.png"
        _save(fig, out)
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
