"""Viscous unsteady truth: moving-mesh URANS of the pitching Joukowski robot with OpenFOAM, shipped as small files.

Run:  nice -n 10 python scripts/cfd_urans.py thesis_sst heldout_q025 ...   (runs one after the other; resumable)
      python scripts/cfd_urans.py --list                                   (the runs and their settings)
      python scripts/cfd_urans.py --ship thesis_sst                        (only re-read a finished run and write its file)

Body, mesh and fluid as the shipped steady library (scripts/cfd_joukowski_library.py): symmetric Joukowski foil,
chord 0.192 m, thickness 0.038 m, gmsh ``medium`` mesh (8 749 cells, circular far field at 25 chords), water
nu = 1.0e-6 m^2/s, rho = 1000 kg/m^3, k-omega SST (or SST-LM), Tu 0.5 %, nu_t/nu = 1. The whole mesh pitches about
mid-chord (x = -0.00225 m in the map frame), alpha(t) = offset + A sin(2 pi f t), pimpleFoam, backward Euler, a fixed
time step (2.5 ms: 2000 steps per 5-s period), started from the steady RANS solution at the mean angle. The last
three periods are kept: wall pressure at all 160 wall faces at every write (>= 100 per period), force and moment
history at every step, and (u, v, p) at 20 Hz on every second point of the steady library's field grid
(x in [-L, L], 71 points; y in [-L/2, L/2], 36 points).

Writes src/lateralline/data/urans_<run>.npz (read with lateralline.io.urans.read_urans_run) and
docs/data/cfd_urans_<run>.json (the metadata and the C_L harmonic fit).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cfd_joukowski_library import CHORD, NU, RHO, _joukowski, _q  # noqa: E402

from lateralline.cfd.case import Flow  # noqa: E402
from lateralline.cfd.mesh import gmsh_mesh, resolution  # noqa: E402
from lateralline.cfd.motion import URANS, PitchMotion  # noqa: E402
from lateralline.cfd.urans import run_urans, write_urans_file  # noqa: E402
from lateralline.io.files import write_json  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
WORK = Path(os.environ.get("LATERALLINE_URANS_WORK", "/tmp/lateralline_urans"))
DT = 2.5e-3  # s

#: name: (speed m/s, amplitude deg, frequency Hz, turbulence, mesh, time-step factor, periods)
RUNS = {
    "thesis_sst": (0.3, 5.0, 0.2, "kOmegaSST", "medium", 1, 4),
    "heldout_q025_sst": (0.25, 5.0, 0.2, "kOmegaSST", "medium", 1, 4),
    "pitch1_k04_sst": (0.3, 1.0, 0.2, "kOmegaSST", "medium", 1, 4),
    "pitch1_k08_sst": (0.3, 1.0, 0.4, "kOmegaSST", "medium", 1, 4),
    "pitch1_k02_sst": (0.3, 1.0, 0.1, "kOmegaSST", "medium", 1, 4),
    "thesis_sst_dt2": (0.3, 5.0, 0.2, "kOmegaSST", "medium", 2, 4),
    "thesis_sstlm": (0.3, 5.0, 0.2, "kOmegaSSTLM", "medium", 1, 4),
    "heldout_a8_f015_sst": (0.3, 8.0, 0.15, "kOmegaSST", "medium", 1, 4),
    "pitch1_k04_sst_fine": (0.3, 1.0, 0.2, "kOmegaSST", "fine", 1, 4),
    "pitch1_k01_sst": (0.3, 1.0, 0.05, "kOmegaSST", "medium", 1, 4),
}
KEEP_PERIODS = 3
#: runs continued from another run's written time (parent, periods): the time-step change over the last period
BRANCH = {"thesis_sst_dt2": ("thesis_sst", 3)}


def _setup(name):
    q, amp, f, turb, mesh, dtf, periods = RUNS[name]
    body = _joukowski()[0]
    x = body.outline[:, 0]
    pivot = (0.5 * float(x.min() + x.max()), 0.0)
    motion = PitchMotion(amp, f, 0.0, pivot)
    period = motion.period
    n20 = 20.0 * period  # writes at the estimator's 20 Hz where they fit a whole number of times in a period
    samples = max(100, int(round(n20))) if abs(n20 - round(n20)) < 1e-9 else 100
    steps = int(np.ceil(period / DT / samples - 1e-9)) * samples * dtf
    solver = URANS(turbulence=turb, steps_per_period=steps, samples_per_period=samples, periods=float(periods))
    return body, Flow(q, 0.0, nu=NU, rho=RHO), motion, solver, mesh


def _mesh(body, mesh):
    mdir = WORK / f"mesh_{mesh}"
    if not (mdir / "mesh.json").is_file():
        from dataclasses import asdict

        info = gmsh_mesh(mdir, body.outline, body.length, body.sharp_te, resolution(mesh, "rans"), name=body.name)
        write_json(mdir / "mesh.json", asdict(info))
    return mdir


def _field_grid():
    gx, gy = np.linspace(-CHORD, CHORD, 141)[::2], np.linspace(-CHORD / 2, CHORD / 2, 71)[::2]
    return gx, gy


def ship(name):
    """Read a finished run and write its shipped file and metadata."""
    body, flow, motion, solver, mesh = _setup(name)
    gx, gy = _field_grid()
    out = ROOT / "src" / "lateralline" / "data" / f"urans_{name}.npz"
    keep = solver.periods - BRANCH[name][1] if name in BRANCH else KEEP_PERIODS
    meta = write_urans_file(out, WORK / name, flow, motion, solver, gx, gy, CHORD, keep_periods=keep, pack=_q, field_dtype=np.float16,
                            extra={"run": name, "mesh_resolution": mesh, "script": f"scripts/cfd_urans.py {name}",
                                   "body": "symmetric Joukowski, chord 0.192 m, thickness 0.038 m (map frame z = zeta + a^2/zeta)"})
    write_json(ROOT / "docs" / "data" / f"cfd_urans_{name}.json", meta)
    fit = meta["cl_fit"]
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB): CL amplitude {fit['amplitude']:.4f}, phase vs alpha "
          f"{fit['phase_deg']:+.2f} deg, solver wall time {meta['wall_time_s']:.0f} s", flush=True)
    return meta


def _prune(case):
    """Delete the written times except the last (restart) once a run is shipped."""
    from lateralline.io.openfoam import time_directories

    for _, d in time_directories(case)[:-1]:
        shutil.rmtree(d)


def _fits(name, solver, motion, stop_at):
    """Whether a run is expected to end before ``stop_at``, at the clock time per step of the runs finished so far."""
    rates = []
    for st in WORK.glob("*/lateralline_urans.json"):
        d = json.loads(st.read_text())
        if d.get("finished") and d.get("wall_time"):
            s = d["solver"]
            dt = d["end_time"] / s["periods"] / s["steps_per_period"]
            t0 = d["branched_from"][1] if d.get("branched_from") else 0.0
            rates.append(d["wall_time"] / ((d["end_time"] - t0) / dt))
    done_t = 0.0
    state = WORK / name / "lateralline_urans.json"
    if state.is_file():
        from lateralline.io.openfoam import time_directories

        t = time_directories(WORK / name)
        done_t = t[-1][0] if t else 0.0
    start_t = BRANCH[name][1] * motion.period if name in BRANCH else 0.0
    steps = (solver.periods * motion.period - max(done_t, start_t)) / (motion.period / solver.steps_per_period)
    per_step = max(rates) if rates else 0.25
    per_step *= 1.3 if solver.turbulence == "kOmegaSSTLM" else 1.0
    end = time.time() + steps * per_step
    if end > stop_at:
        print(f"{time.strftime('%H:%M:%S')} {name}: not started: {steps:.0f} steps at {per_step:.3f} s would end at "
              f"{time.strftime('%H:%M', time.localtime(end))}, after the stop time {time.strftime('%H:%M', time.localtime(stop_at))}",
              flush=True)
        return False
    return True


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="*", help=f"runs, in order: {', '.join(RUNS)}")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--ship", action="store_true", help="only read finished runs and write their files")
    ap.add_argument("--prune", action="store_true", help="after shipping, delete the written times but the last (restart)")
    ap.add_argument("--stop-at", type=float, default=None, metavar="UNIX_TIME",
                    help="start a run only if it is expected to finish by then (seconds per step from the finished runs)")
    args = ap.parse_args(argv)
    if args.stop_at is None and (WORK / "STOP_AT").is_file():  # a stop time set while a queue of runs is going
        args.stop_at = float((WORK / "STOP_AT").read_text())
    if args.list or not args.runs:
        for n in RUNS:
            b, fl, m, s, mesh = _setup(n)
            print(f"{n}: Q {fl.speed} m/s, +-{m.amplitude_deg} deg at {m.frequency_hz} Hz (k = {m.reduced_frequency(fl.speed, CHORD):.3f}), "
                  f"{s.turbulence}, {mesh}, dt {m.period / s.steps_per_period * 1e3:.3g} ms, {s.periods:g} periods, "
                  f"{s.steps_per_period * s.periods:.0f} steps")
        return
    for n in args.runs:
        if n not in RUNS:
            raise SystemExit(f"unknown run {n!r}; choose from {', '.join(RUNS)}")
    for n in args.runs:
        body, flow, motion, solver, mesh = _setup(n)
        if not args.ship and args.stop_at is not None and not _fits(n, solver, motion, args.stop_at):
            continue
        if not args.ship:
            t0 = time.perf_counter()
            print(f"{time.strftime('%H:%M:%S')} {n}: running", flush=True)
            branch = (WORK / BRANCH[n][0], BRANCH[n][1] * motion.period) if n in BRANCH else None
            st = run_urans(WORK / n, flow, motion, solver, _mesh(body, mesh), branch_from=branch,
                           steady_dir=WORK / f"steady_{mesh}_{flow.speed}_{solver.turbulence}")
            print(f"{time.strftime('%H:%M:%S')} {n}: finished, solver {st['wall_time']:.0f} s, this call {time.perf_counter() - t0:.0f} s", flush=True)
        try:
            ship(n)
        except Exception:  # a reader problem must not stop the queue of runs: --ship rereads the kept case
            import traceback

            traceback.print_exc()
            continue
        if args.prune:
            _prune(WORK / n)


if __name__ == "__main__":
    main()
