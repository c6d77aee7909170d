"""Run a pitching-body URANS case end to end (restartable) and read its time history.

:func:`run_urans` starts from a steady RANS solution at the mean angle on the
same mesh (so the start-up transient is the motion's, not the impulsive
start's), runs ``pimpleFoam`` on the rotating mesh (:mod:`.motion`) and, when
called again on an unfinished case, continues from its latest time.
:func:`read_urans` turns the written times into arrays: wall pressure at every
wall face and every write, the force history at every step, and (u, v, p) on
field points at a chosen rate, all in the body frame.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np

from lateralline.errors import ModelFileError

from ..io.files import write_json
from .analysis import read_force_coeffs
from .case import SteadyRANS
from .motion import copy_initial_fields, write_urans_case
from .run import parse_residuals, run_foam
from .solve import copy_mesh, solve_steady

__all__ = ["run_urans", "run_motion_case", "read_urans", "write_urans_file", "openfoam_version", "clock_time", "STATE"]

#: the run record in a URANS case directory
STATE = "lateralline_urans.json"


def clock_time(case_dir):
    """Wall-clock seconds of every ``pimpleFoam`` log of a case (restarts summed).

    Parameters
    ----------
    case_dir : str or Path
        The case.

    Returns
    -------
    float
        Sum of each log's last ``ClockTime`` [s].
    """
    total = 0.0
    for log in sorted(Path(case_dir).glob("log.pimpleFoam*")):
        m = re.findall(r"ClockTime = ([-+\deE.]+) s", log.read_text(errors="replace"))
        total += float(m[-1]) if m else 0.0
    return total


def _latest(case):
    from .read import time_directories

    t = time_directories(case)
    return t[-1][0] if t else 0.0


def _branch(src, dst, t_branch):
    """A new case continuing another one from its written time ``t_branch`` (mesh, dictionaries, that time)."""
    import shutil

    from .read import time_directories

    match = [d for t, d in time_directories(src) if abs(t - t_branch) <= 1e-9 * max(1.0, abs(t_branch))]
    if not match:
        raise ModelFileError(f"{src}: no written time {t_branch:g} s to branch from")
    dst.mkdir(parents=True, exist_ok=True)
    for d in ("constant", "system"):
        if (dst / d).exists():
            shutil.rmtree(dst / d)
        shutil.copytree(src / d, dst / d)
    for name in ("log.checkMesh",):
        if (src / name).is_file():
            shutil.copy2(src / name, dst / name)
    shutil.copytree(match[0], dst / match[0].name, dirs_exist_ok=True)


def run_urans(case_dir, flow, motion, solver, mesh_dir, steady_dir=None, steady_iterations=1200, timeout=None,
              branch_from=None):
    """Run (or continue) one moving-mesh URANS case.

    Parameters
    ----------
    case_dir : str or Path
        The case (created; an unfinished one is continued from its latest time).
    flow : Flow
        Free stream and fluid (``alpha_deg`` is replaced by the motion's offset).
    motion : PitchMotion
        The pitch.
    solver : URANS
        Model and time stepping.
    mesh_dir : str or Path
        A meshed case (its mesh is copied).
    steady_dir : str or Path, optional
        Where the steady start is computed (or found, if already there);
        default ``case_dir + "_steady"``.
    steady_iterations : int
        Iteration limit of the steady start.
    timeout : float, optional
        Seconds before ``pimpleFoam`` is killed.
    branch_from : tuple of (str or Path, float), optional
        ``(case, time)``: continue another finished case of the same body,
        flow and motion from its written ``time`` [s] with this solver's
        settings (e.g. half the time step), instead of starting from the
        steady solution.

    Returns
    -------
    dict
        ``end_time`` [s], ``wall_time`` [s] (solver clock time, restarts
        summed), ``steady`` (the steady start's result) and ``restarted``.
    """
    from dataclasses import replace

    case = Path(case_dir)
    steady_dir = Path(str(case) + "_steady") if steady_dir is None else Path(steady_dir)
    end = solver.periods * motion.period
    state_file = case / STATE
    import json

    state = json.loads(state_file.read_text()) if state_file.is_file() else {}
    if state.get("finished"):
        return state
    if branch_from is not None and not state:
        parent = json.loads((Path(branch_from[0]) / STATE).read_text())
        _branch(Path(branch_from[0]), case, float(branch_from[1]))
        steady_dir = Path(branch_from[0]).parent / "none"
        state = {"branched_from": [str(branch_from[0]), float(branch_from[1])], "steady": parent.get("steady")}
    if branch_from is None and not (steady_dir / "steady.json").is_file():
        sflow = replace(flow, alpha_deg=float(motion.offset_deg))
        r = solve_steady(steady_dir, sflow, SteadyRANS(iterations=steady_iterations, turbulence=solver.turbulence),
                         mesh_from=mesh_dir, cof_r=motion.pivot)
        write_json(steady_dir / "steady.json", r.as_dict())
    steady = state["steady"] if branch_from is not None else json.loads((steady_dir / "steady.json").read_text())
    restart = bool(state) and _latest(case) > 0
    if not restart:
        copy_mesh(mesh_dir, case)
        write_urans_case(case, flow, motion, solver)
        copy_initial_fields(steady_dir, case)
    else:
        write_urans_case(case, flow, motion, solver, restart=True)
    state = {"started": state.get("started", time.time()), "solver": solver.as_dict(), "steady": steady,
             "motion": {"amplitude_deg": motion.amplitude_deg, "frequency_hz": motion.frequency_hz,
                        "offset_deg": motion.offset_deg, "pivot": list(motion.pivot)},
             "flow": {"speed": flow.speed, "nu": flow.nu, "rho": flow.rho,
                      "turbulence_intensity": flow.turbulence_intensity, "viscosity_ratio": flow.viscosity_ratio},
             "finished": False, **({"branched_from": state["branched_from"]} if "branched_from" in state else {})}
    write_json(state_file, state)
    n = len(list(case.glob("log.pimpleFoam*")))
    run_foam("pimpleFoam", case, log_name="log.pimpleFoam" + (f".restart{n}" if restart else ""), timeout=timeout)
    if _latest(case) < end * (1 - 1e-9):
        raise ModelFileError(f"{case}: pimpleFoam stopped at t = {_latest(case):g} s before the end {end:g} s")
    state.update(finished=True, end_time=end, wall_time=clock_time(case), restarted=restart)
    write_json(state_file, state)
    return state


def _residual_summary(case, t_from):
    out = {}
    for log in sorted(Path(case).glob("log.pimpleFoam*")):
        t, res = parse_residuals(log.read_text(errors="replace"))
        keep = t >= t_from
        for k, v in res.items():
            if keep.any():
                out.setdefault(k, []).append(v[keep])
    return {k: {"median": float(np.nanmedian(np.concatenate(v))), "max": float(np.nanmax(np.concatenate(v)))}
            for k, v in out.items()}


def read_urans(case_dir, motion, field_points=None, field_rate_hz=20.0, t_start=None, t_end=None):
    """The written history of a URANS case as arrays in the body frame.

    Parameters
    ----------
    case_dir : str or Path
        A run case.
    motion : PitchMotion
        Its motion (to turn the velocity into body axes).
    field_points : ndarray, shape (P, 2), optional
        Points [m] (body frame) where (u, v, p) is interpolated.
    field_rate_hz : float
        Rate of the field frames [Hz] (the writes at multiples of ``1/rate``).
    t_start : float, optional
        First time kept [s] (default all).
    t_end : float, optional
        Last time kept [s] (default all).

    Returns
    -------
    dict of str to ndarray
        ``wall_t`` (W,) [s]; ``wall_p`` (W, m) [Pa] at the wall faces
        ``wall_x``, ``wall_y`` (m,) [m], face ``i`` between the wall polygon's
        nodes ``wall_nodes`` (m, 2) [m] ``i`` and ``i + 1``; ``force_t`` (S,) [s] and ``cl``,
        ``cd``, ``cm`` (S,) at every step; with ``field_points``:
        ``field_t`` (F,) [s] and ``field_u``, ``field_v`` (F, P) [m/s]
        (absolute velocity, body-frame components), ``field_p`` (F, P) [Pa];
        ``residuals`` (dict: median and max initial residual per field over
        the kept window).
    """
    from .read import PointInterpolator, read_fields, time_directories

    case = Path(case_dir)
    t0 = -np.inf if t_start is None else float(t_start) - 1e-9
    t1 = np.inf if t_end is None else float(t_end) + 1e-9
    times = [(t, d) for t, d in time_directories(case) if t0 <= t <= t1]
    if not times:
        raise ModelFileError(f"{case}: no written time at or after {t_start!r} s")
    wall_t, wall_p, field_t, fu, fv, fp = [], [], [], [], [], []
    ip = None
    step = 1.0 / field_rate_hz
    for t, d in times:
        f = read_fields(case, time=d.name)
        wall_t.append(t)
        wall_p.append(f.wall_p)
        if field_points is None or abs(t / step - round(t / step)) > 1e-6:
            continue
        if ip is None:
            pts = np.asarray(field_points, dtype=float).reshape(-1, 2)
            ip = PointInterpolator(f, pts[:, 0], pts[:, 1])
        th = -np.deg2rad(motion.alpha_deg(t) - motion.offset_deg)  # the mesh's rotation at t
        c, s = np.cos(th), np.sin(th)
        u, v = c * f.u + s * f.v, -s * f.u + c * f.v
        field_t.append(t)
        fu.append(ip(u))
        fv.append(ip(v))
        fp.append(ip(f.p, f.wall_p))
    co = read_force_coeffs(case)
    keep = (co["time"] >= t0) & (co["time"] <= t1)
    out = {"wall_t": np.array(wall_t), "wall_p": np.array(wall_p), "wall_x": f.wall_x, "wall_y": f.wall_y,
           "wall_nodes": f.wall_nodes,
           "force_t": co["time"][keep], "cl": co["Cl"][keep], "cd": co["Cd"][keep], "cm": co["Cm"][keep],
           "residuals": _residual_summary(case, t0)}
    if field_points is not None:
        out.update(field_t=np.array(field_t), field_u=np.array(fu), field_v=np.array(fv), field_p=np.array(fp))
    return out



def openfoam_version():
    """The installed OpenFOAM package version (Debian ``dpkg-query``), or ``""``.

    Returns
    -------
    str
        e.g. ``"1912.200626-2"``.
    """
    import subprocess

    try:
        return subprocess.run(["dpkg-query", "-W", "-f", "${Version}", "openfoam"], capture_output=True, text=True,
                              timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def write_urans_file(path, case_dir, flow, motion, solver, x, y, length, keep_periods=3, field_rate_hz=20.0, extra=None,
                     pack=None, field_dtype=np.float32):
    """Read a finished URANS case and write it as one small ``.npz`` (the layout of :mod:`lateralline.io.urans`).

    Parameters
    ----------
    path : str or Path
        The file written (atomically).
    case_dir : str or Path
        The finished case (:func:`run_urans`).
    flow : Flow
        Its free stream.
    motion : PitchMotion
        Its motion.
    solver : URANS
        Its settings.
    x, y : ndarray, shape (nx,), (ny,)
        Field grid [m] (body frame).
    length : float
        Chord / reference length [m].
    keep_periods : float
        Periods kept at the end of the run.
    field_rate_hz : float
        Rate of the field frames [Hz]; every write if the writes do not fall on multiples of ``1 / rate``.
    extra : dict, optional
        More metadata.
    pack : callable, optional
        Applied to the wall pressure before writing (e.g. a rounding that
        compresses); default float32.
    field_dtype : numpy dtype
        Storage of the field frames (``float16``: relative precision 5e-4,
        half the size).

    Returns
    -------
    dict
        The metadata written (with the C_L fit ``cl_fit``).
    """
    import json
    import os

    from ..io.files import write_npz
    from .mesh import read_mesh_meta
    from .motion import harmonic_fit

    case = Path(case_dir)
    pack = (lambda a: np.asarray(a, dtype=np.float32)) if pack is None else pack
    state = json.loads((case / STATE).read_text())
    t_end = solver.periods * motion.period
    t_start = t_end - keep_periods * motion.period
    per = field_rate_hz * motion.period / solver.samples_per_period
    rate = field_rate_hz if abs(per - round(per)) < 1e-9 and round(per) >= 1 else solver.samples_per_period / motion.period
    GX, GY = np.meshgrid(x, y)
    t0 = time.perf_counter()
    r = read_urans(case, motion, np.column_stack([GX.ravel(), GY.ravel()]), field_rate_hz=rate, t_start=t_start, t_end=t_end)
    def fit_or_none(y):
        try:
            return harmonic_fit(r["force_t"], y, motion.frequency_hz)
        except ModelFileError:  # less than a period kept (a trial run)
            return None

    fit = fit_or_none(r["cl"])
    per_period = []  # the start-up transient left in the kept window: one fit per period
    for j in range(int(round(keep_periods))):
        sel = (r["force_t"] >= t_start + j * motion.period - 1e-9) & (r["force_t"] <= t_start + (j + 1) * motion.period + 1e-9)
        per_period.append(harmonic_fit(r["force_t"][sel], r["cl"][sel], motion.frequency_hz, periods=1))
    mesh = read_mesh_meta(case)
    from .read import read_cell_geometry

    mesh["cells"] = int(len(read_cell_geometry(case)["x"]))
    version = openfoam_version()
    meta = {
        "speed_m_s": flow.speed, "reynolds": flow.reynolds(length), "nu_m2_s": flow.nu, "rho_kg_m3": flow.rho,
        "chord_m": length,
        "motion": {"amplitude_deg": motion.amplitude_deg, "frequency_hz": motion.frequency_hz, "offset_deg": motion.offset_deg,
                   "pivot_m": list(motion.pivot), "reduced_frequency_k": motion.reduced_frequency(flow.speed, length),
                   "law": "alpha(t) = offset + amplitude sin(2 pi f t); the mesh turns by -(alpha - offset) about the pivot"},
        "solver": f"OpenFOAM {version or 'v1912'} pimpleFoam, dynamicMotionSolverFvMesh solidBody oscillatingRotatingMotion, "
                  f"{solver.turbulence}, backward Euler, fixed time step, PIMPLE {solver.n_outer} outer x "
                  f"{solver.n_correctors} pressure correctors, movingWallVelocity body",
        "openfoam_version": version, "turbulence": solver.turbulence, "settings": solver.as_dict(),
        "time_step_s": motion.period / solver.steps_per_period, "write_interval_s": motion.period / solver.samples_per_period,
        "kept_from_s": t_start, "kept_to_s": t_end, "field_rate_hz": rate,
        "cells": mesh["cells"], "mesh": {k: v for k, v in mesh.items() if k not in ("wall",)},
        "wall_time_s": state.get("wall_time"), "restarted": state.get("restarted"),
        "read_time_s": time.perf_counter() - t0, "load_average_at_write": list(os.getloadavg()),
        "steady_start": state.get("steady"), "residuals_initial_kept_window": r["residuals"],
        "cl_fit": fit, "cl_fit_per_period": per_period,
        "cd_fit": fit_or_none(r["cd"]), "cm_fit": fit_or_none(r["cm"]),
        "frames": "velocity: absolute (laboratory) velocity in body-frame components; positions: body frame (the mesh at "
                  "t = 0); p relative to the far field [Pa]; forces in the wind axes of the mean flow, moment about the "
                  "pivot, nose-up positive, coefficients on 0.5 rho Q^2 c span",
        **(extra or {}),
    }
    shape = (-1, len(y), len(x))
    write_npz(path, wall_t=r["wall_t"], wall_x=r["wall_x"].astype(np.float32), wall_y=r["wall_y"].astype(np.float32),
              wall_nodes=np.asarray(r["wall_nodes"], np.float64),
              wall_p=pack(r["wall_p"]), force_t=r["force_t"], cl=r["cl"].astype(np.float32), cd=r["cd"].astype(np.float32),
              cm=r["cm"].astype(np.float32), field_t=r["field_t"], x=np.asarray(x, np.float32), y=np.asarray(y, np.float32),
              u=r["field_u"].reshape(shape).astype(field_dtype), v=r["field_v"].reshape(shape).astype(field_dtype),
              p=r["field_p"].reshape(shape).astype(field_dtype), field_dtype=np.array(np.dtype(field_dtype).name),
              meta=np.array(json.dumps(meta)))
    return meta


def run_motion_case(body, grid, flow, motion, out_dir, turbulence="kOmegaSST", periods=4.0, steps_per_period=2000,
                    quick=False, field_rate_hz=20.0, force=False, announce=None):
    """One pitching-body URANS run of any lateralline body, resumable, written as ``DIR/urans.npz`` (``lateralline cfd --motion``).

    Parameters
    ----------
    body : lateralline.bodies.Body
        The body (meshed with gmsh, ``medium`` or ``quick``).
    grid : lateralline.flow.FieldGrid
        Field grid of the (u, v, p) frames.
    flow : Flow
        Free stream and fluid.
    motion : PitchMotion
        The pitch (about its pivot).
    out_dir : str or Path
        Run directory: ``mesh/``, ``steady/``, ``case/`` (continued when the
        command is run again), ``urans.npz``, ``setup.json``.
    turbulence : {"kOmegaSST", "kOmegaSSTLM"}
        Model.
    periods : float
        Periods run; the last ``min(3, periods - 1)`` (at least half a
        period) are written.
    steps_per_period : int
        Time steps per period (a multiple of the writes per period, 100 or
        ``field_rate_hz`` per second, whichever is more).
    quick : bool
        Coarse mesh and a short steady start (tests, trials).
    field_rate_hz : float
        Field frame rate [Hz] (the estimator's sample rate).
    force : bool
        Reuse a directory that holds another set-up's run.
    announce : callable, optional
        Called once with a one-line description before anything runs.

    Returns
    -------
    dict
        The metadata written with ``urans.npz``; ``path`` the file.
    """
    import json

    from ..errors import ConfigError
    from .library import cfd_body
    from .mesh import gmsh_mesh, resolution
    from .motion import URANS

    out = Path(out_dir)
    n20 = field_rate_hz * motion.period
    samples = max(100, int(round(n20))) if abs(n20 - round(n20)) < 1e-6 else 100
    steps = int(np.ceil(steps_per_period / samples - 1e-9)) * samples
    solver = URANS(turbulence=turbulence, steps_per_period=steps, samples_per_period=samples, periods=float(periods))
    cb = cfd_body(body)
    setup = {"body": cb.name, "speed": flow.speed, "nu": flow.nu, "motion": [motion.amplitude_deg, motion.frequency_hz,
             motion.offset_deg, list(motion.pivot)], "solver": solver.as_dict(), "quick": bool(quick)}
    sfile = out / "setup.json"
    if sfile.is_file() and json.loads(sfile.read_text()) != json.loads(json.dumps(setup)) and not force:
        raise ConfigError(f"{out} holds a URANS run of another set-up; use another --out or --force")
    if not sfile.is_file() and out.is_dir() and any(out.iterdir()) and not force:
        raise ConfigError(f"{out} is not empty and not a URANS run directory; use another --out or --force")
    out.mkdir(parents=True, exist_ok=True)
    write_json(sfile, setup)
    if announce is not None:
        announce(f"cfd: URANS of {cb.name} pitching +-{motion.amplitude_deg:g} deg at {motion.frequency_hz:g} Hz "
                 f"(k = {motion.reduced_frequency(flow.speed, cb.length):.3f}), {turbulence}, {periods:g} periods of "
                 f"{steps} steps, in {out}{' (quick mesh)' if quick else ''}")
    mesh = out / "mesh"
    if not (mesh / "constant" / "polyMesh" / "owner").is_file():
        gmsh_mesh(mesh, cb.outline, cb.length, cb.sharp_te, resolution("quick" if quick else "medium", "rans"), name=cb.name)
    run_urans(out / "case", flow, motion, solver, mesh, steady_dir=out / "steady", steady_iterations=100 if quick else 1200)
    keep = max(0.5, min(3.0, periods - 1.0)) if periods > 1 else periods / 2
    path = out / "urans.npz"
    meta = write_urans_file(path, out / "case", flow, motion, solver, grid.x, grid.y, cb.length, keep_periods=keep,
                            field_rate_hz=field_rate_hz, extra={"body_name": cb.name, "mesh_resolution": "quick" if quick else "medium"})
    return {**meta, "path": str(path)}
