"""Regenerate the validation tables of docs/unsteady.md, "Unsteady potential flow" (Markdown on stdout too).

Run:  nice python scripts/unsteady_tables.py > /tmp/unsteady.md
(about 10 minutes on 2 shared cores).  Writes the tables between the page's
``generated`` markers (scripts/pages.py).  References written out here as in
tests/flow/test_unsteady.py: Wagner's function from Theodorsen's C(k) by its
cosine transform, Theodorsen's pitch lift with the added-mass terms.
"""

from __future__ import annotations

import os
import time

import numpy as np
from pages import page, start
from scipy.integrate import quad
from scipy.special import hankel2

from lateralline.bodies import panel_body
from lateralline.flow import Harmonic, RigidMotion, simulate_unsteady

AMP = np.radians(1.0)
S_REPORT = (1.0, 2.0, 5.0, 10.0)


def theodorsen(k):
    h1, h0 = hankel2(1, k), hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def wagner(s):
    f = lambda k: theodorsen(k).imag / k if k > 0 else 0.0  # noqa: E731
    head = quad(f, 0.0, 50.0, weight="cos", wvar=s, limit=400)[0]
    tail = quad(f, 50.0, np.inf, weight="cos", wvar=s, limit=400)[0]
    return 1.0 + 2.0 / np.pi * (head + tail)


def theodorsen_pitch(k, a):
    return (np.pi * (1j * k + a * k * k) + 2.0 * np.pi * theodorsen(k) * (1.0 + 1j * k * (0.5 - a))) / (2.0 * np.pi)


def wagner_row(foil, n, ds, core=0.02):
    body = panel_body(foil, n_panels=n, chord=1.0)
    motion = RigidMotion(alpha=Harmonic(mean=AMP), speed=Harmonic(mean=1.0))
    dt = 0.5 * ds
    run = simulate_unsteady(body, motion, dt, int(round(max(S_REPORT) / ds)), start="rest", density=1.0, core=core)
    ratio = run.cl / body.solve(AMP).cl_pressure
    s = 2.0 * run.times
    errs = [ratio[np.argmin(np.abs(s - v))] / wagner(v) - 1.0 for v in S_REPORT]
    return errs, run.seconds_per_step


def wagner_tables():
    print("### Wagner: indicial lift after an impulsive start at 1°\n")
    print("C_L(s) / C_L,steady (the steady panel method's lift at the same angle) against Wagner's Φ(s), "
          f"Φ(1, 2, 5, 10) = {', '.join(f'{wagner(v):.4f}' for v in S_REPORT)} (s in semichords).\n")
    print("| foil | panels | Δs (semichords) | error s = 1 | s = 2 | s = 5 | s = 10 | ms per step |")
    print("|---|---|---|---|---|---|---|---|")
    rows = [("naca0001", 80, 0.05), ("naca0001", 160, 0.05), ("naca0001", 320, 0.05),
            ("naca0001", 160, 0.1), ("naca0001", 160, 0.025),
            ("naca0003", 160, 0.05), ("naca0006", 160, 0.05), ("naca0012", 160, 0.05)]
    for foil, n, ds in rows:
        errs, sec = wagner_row(foil, n, ds)
        print(f"| {foil.upper()} | {n} | {ds:g} | " + " | ".join(f"{100 * e:+.2f} %" for e in errs) + f" | {1e3 * sec:.1f} |")
    print()


def pitch_response(foil, n, k, a=0.0, spp=100, semichords=80.0, core=0.02, far_wake=10.0):
    body = panel_body(foil, n_panels=n, chord=1.0)
    f = k / np.pi
    periods = int(np.ceil(semichords * k / (2.0 * np.pi))) + 1
    motion = RigidMotion(alpha=Harmonic(amplitude=AMP, frequency=f), speed=Harmonic(mean=1.0), pivot=0.5 * a + 0j)
    run = simulate_unsteady(body, motion, 1.0 / (f * spp), periods * spp, start="steady", density=1.0,
                            core=core, far_wake=far_wake)
    t, cl = run.times[-spp:], run.cl[-spp:]
    om = 2.0 * np.pi * f
    _, c, s = np.linalg.lstsq(np.stack([np.ones_like(t), np.cos(om * t), np.sin(om * t)], 1), cl, rcond=None)[0]
    h = (s + 1j * c) / (body.solve(AMP).cl_pressure)
    ref = theodorsen_pitch(k, a)
    return h, ref, run.seconds_per_step


def _fmt(h, ref):
    return (f"{abs(h):.4f} | {abs(ref):.4f} | {100 * (abs(h) / abs(ref) - 1):+.2f} % | {np.degrees(np.angle(h)):+.2f}° | "
            f"{np.degrees(np.angle(ref)):+.2f}° | {np.degrees(np.angle(h / ref)):+.2f}°")


def theodorsen_tables():
    print("### Theodorsen: pitch ±1° about mid-chord\n")
    print("|C_L| / (C_L,α α₀) and the phase of C_L against α (lead positive); C_L,α the steady panel method's "
          "lift slope; 100 steps per period, the last of ≥ 80 semichords fitted.\n")
    print("| foil | k | amplitude | Theodorsen | error | phase | Theodorsen | error |")
    print("|---|---|---|---|---|---|---|---|")
    for foil in ("naca0001", "naca0003"):
        for k in (0.1, 0.2, 0.4, 0.8):
            h, ref, _ = pitch_response(foil, 120, k)
            print(f"| {foil.upper()} | {k:g} | {_fmt(h, ref)} |")
    h, ref, _ = pitch_response("naca0001", 120, 0.4, a=-0.5)
    print(f"| NACA0001, quarter-chord pivot | 0.4 | {_fmt(h, ref)} |")
    h, ref, _ = pitch_response("joukowski", 120, 0.4)
    print(f"| thesis Joukowski foil (20 % thick) | 0.4 | {_fmt(h, ref)} |")
    print()
    print("### Convergence at k = 0.4 (NACA 0001, mid-chord pivot)\n")
    print("| changed | amplitude | Theodorsen | error | phase | Theodorsen | error | ms per step |")
    print("|---|---|---|---|---|---|---|---|")
    cases = [("reference: 120 panels, 100 steps/period, core 0.02c, far wake 10c", {}),
             ("60 panels", {"n": 60}), ("240 panels", {"n": 240}),
             ("50 steps/period", {"spp": 50}), ("200 steps/period", {"spp": 200}),
             ("core 0.01c", {"core": 0.01}), ("core 0.05c", {"core": 0.05}),
             ("far wake 5c", {"far_wake": 5.0}), ("far wake 20c", {"far_wake": 20.0}),
             ("fit after 160 semichords", {"semichords": 160.0})]
    for label, kw in cases:
        n = kw.pop("n", 120)
        h, ref, sec = pitch_response("naca0001", n, 0.4, **kw)
        print(f"| {label} | {_fmt(h, ref)} | {1e3 * sec:.1f} |")
    print(f"\n(load average during the run: {os.getloadavg()[0]:.1f} on 2 cores)\n")


if __name__ == "__main__":
    t0 = time.time()
    with page("unsteady.md"):
        start("unsteady-wagner")
        wagner_tables()
        start("unsteady-theodorsen")
        theodorsen_tables()
    print(f"({time.time() - t0:.0f} s)")
