"""A scenario's library of (Q, alpha) cases run with OpenFOAM, delivered as one snapshot set.

The cases are those of the potential-flow library (every speed times every
angle of attack of ``library``), each a steady k-omega SST run
(:class:`~lateralline.cfd.case.SteadyRANS`) on one gmsh mesh of the body,
run by the resumable sweep (:func:`~lateralline.cfd.sweep.run_sweep`).  The
result is a :class:`~lateralline.flow.SnapshotSet` on the scenario's field
grid: u, v, p interpolated from the cell centres (NaN-free: points inside
the body or outside the mesh are masked), the surface pressure at the
scenario's probes, no-slip wall velocity, the flow parameters, and the
forces and convergence of every case in its attributes.  Cases that did not
converge are left out of the set (and named in ``attrs["not_converged"]``):
an unconverged field is never used silently.
"""

from __future__ import annotations

import fcntl
import json
import os
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..errors import ConfigError, ModelFileError
from ..flow.snapshots import SnapshotSet
from ..io.files import MARKER, _marker_kind, write_json, write_text
from ..io.viscous import library_path, read_truth_library
from .case import SteadyRANS
from .mesh import resolution
from .run import require_openfoam
from .sweep import BodyOutline, check_scheduler, library_cases, load_library, run_sweep

__all__ = ["cfd_body", "library_settings", "run_library", "library_snapshots", "shipped_library", "check_workers", "WORKER_GB", "LOCK"]

#: kind stored in the marker of a sweep directory (``lateralline cfd --out``)
KIND = "cfd"


def cfd_body(body, n=800):
    """The outline the mesher needs from any lateralline body.

    Parameters
    ----------
    body : lateralline.bodies.Body
        A conformal or panel body.
    n : int
        Outline points (uniform in the surface parameter).

    Returns
    -------
    BodyOutline
        Counter-clockwise outline [m] without the repeated closing point,
        characteristic length [m], sharp trailing edge where the body has a
        Kutta condition.
    """
    z = np.asarray(body.outline(n), dtype=complex)
    if len(z) > 2 and abs(z[-1] - z[0]) <= 1e-12 * max(1.0, float(np.max(np.abs(z)))):
        z = z[:-1]
    return BodyOutline(np.column_stack([z.real, z.imag]), float(body.length), bool(body.kutta), str(body.name))


def library_settings(quick=False, iterations=None):
    """Mesh resolution and solver settings of a library run.

    Parameters
    ----------
    quick : bool
        The coarse ``quick`` mesh (about 2 000 cells) and at most 400
        iterations, for tests and trials; else the ``medium`` mesh and 1200.
    iterations : int, optional
        Overrides the iteration limit.

    Returns
    -------
    res : Resolution
    solver : SteadyRANS
    """
    res = resolution("quick" if quick else "medium", "rans")
    n = iterations if iterations is not None else (400 if quick else 1200)
    solver = SteadyRANS(iterations=n, min_iterations=min(200 if quick else 500, n), stop_window=100 if quick else 300)
    return res, solver


#: memory of one local worker with its OpenFOAM case (a 2-D simpleFoam run and the Dask process) [GB]
WORKER_GB = 0.5


def check_workers(n_workers, memory_limit_gb):
    """Refuse a local cluster larger than the machine or the memory budget, before anything starts.

    Parameters
    ----------
    n_workers : int or None
        ``--workers`` (None: one per core).
    memory_limit_gb : float
        ``run.memory_limit_gb`` [GB].

    Raises
    ------
    ConfigError
        Naming the option, the estimate and the limit.
    """
    if n_workers is None:
        return
    cores = os.cpu_count() or 1
    need = n_workers * WORKER_GB
    if n_workers > 64 * cores or need > memory_limit_gb:
        raise ConfigError(f"--workers {n_workers}: {n_workers} OpenFOAM workers need about {need:.3g} GB "
                          f"({WORKER_GB:g} GB each), over run.memory_limit_gb = {memory_limit_gb:g} "
                          f"(this machine has {cores} cores)")


#: the lock file of a sweep directory: one `lateralline cfd` at a time in it
LOCK = ".lateralline-cfd.lock"


@contextmanager
def _locked(out):
    """Hold the sweep directory's lock for the run; a second run into it is refused in one line."""
    try:
        fd = os.open(out / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise ConfigError(f"--out {str(out)!r} is not writable: {exc.strerror or exc}") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            other = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            raise ConfigError(f"--out {str(out)!r} is in use by another `lateralline cfd` (process {other}); "
                              "wait for it, or choose another directory") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the lock


def _claim(out, setup, force):
    """Make ``out`` a sweep directory of this setup (or check that it is one)."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {str(out)!r} exists and is not a directory")
    if out.is_dir() and any(out.iterdir()) and _marker_kind(out) != KIND:
        raise ConfigError(f"--out {str(out)!r} is not the directory of a `lateralline cfd` sweep; choose another directory")
    old = out / "sweep.json"
    if old.is_file() and not force:
        try:
            before = json.loads(old.read_text())
        except (OSError, ValueError):
            before = None
        if before is not None and before != setup:
            diff = sorted(k for k in set(before) | set(setup) if before.get(k) != setup.get(k))
            raise ConfigError(f"--out {str(out)!r} holds a sweep of another setup (differs in {', '.join(diff)}); "
                              "choose another directory, or --force to run this setup there (finished cases of the "
                              "same names are kept)")
    try:
        out.mkdir(parents=True, exist_ok=True)
        if not (out / MARKER).is_file():
            write_text(out / MARKER, json.dumps({"kind": KIND}) + "\n")
        write_json(out / "sweep.json", setup)
    except OSError as exc:
        raise ConfigError(f"--out {str(out)!r} is not writable: {exc.strerror or exc}") from None


def run_library(body, grid, speeds, alphas_deg, probe_theta, out_dir, nu=1.0e-6, rho=1000.0, quick=False,
                scheduler=None, n_workers=None, progress=True, iterations=None, force=False, announce=None):
    """Run every (Q, alpha) case of a library (resumably) and return the snapshot set of the converged ones.

    Parameters
    ----------
    body : lateralline.bodies.Body
        The robot body (its outline is meshed).
    grid : lateralline.flow.FieldGrid
        Field grid of the snapshots [m].
    speeds : sequence of float
        Free-stream speeds [m/s].
    alphas_deg : sequence of float
        Angles of attack [deg]; every speed with every angle.
    probe_theta : numpy.ndarray, shape (S,)
        Surface parameters of the probes [rad] (the body's ``surface_point``).
    out_dir : str or pathlib.Path
        The sweep directory: finished cases are kept there and reused.
    nu : float
        Kinematic viscosity [m^2/s].
    rho : float
        Density [kg/m^3].
    quick : bool
        Coarse mesh and short runs (:func:`library_settings`).
    scheduler : str, optional
        Dask scheduler address; None: a local cluster; ``"serial"``: no dask.
    n_workers : int, optional
        Workers of the local cluster (default one per core).
    progress : bool or callable
        As :func:`~lateralline.cfd.sweep.run_sweep`.
    iterations : int, optional
        Iteration limit per case.
    force : bool
        Run in a directory that holds a sweep of another setup.
    announce : callable, optional
        Called once as ``announce(n_cases)`` after the scheduler and the
        output directory are checked, before any mesh or case runs (so an
        error before it is the only line printed).

    Returns
    -------
    snapshots : SnapshotSet
        The converged cases (see the module notes).
    summary : dict
        The sweep's summary (``done``, ``ran``, ``skipped``, ``failed``,
        ``not_converged``, ``wall_time`` [s]) and the per-case ``table``.

    Raises
    ------
    ConfigError
        Bad settings, an unusable output directory, missing OpenFOAM, gmsh or
        dask, a scheduler that does not answer, a full disk.
    GeometryError
        The body cannot be meshed.
    ModelFileError
        No case converged.
    """
    out = Path(out_dir)
    res, solver = library_settings(quick, iterations)
    cb = cfd_body(body)
    speeds = [float(q) for q in speeds]
    alphas = [float(a) for a in alphas_deg]
    theta = np.asarray(probe_theta, dtype=float).ravel()
    surf = np.asarray(body.surface_point(theta), dtype=complex)
    X, Y = np.meshgrid(grid.x, grid.y)
    setup = {"body": cb.name, "body_key": cb.key(res), "resolution": asdict(res), "solver": asdict(solver), "nu": float(nu),
             "rho": float(rho), "field_grid": [float(grid.x_min), float(grid.x_max), float(grid.y_min), float(grid.y_max),
                                               int(grid.nx), int(grid.ny)],
             "probe_theta_sha": _digest(theta)}
    require_openfoam()  # OpenFOAM missing: one line, nothing written
    check_scheduler(scheduler)  # a cluster that does not answer: one line, nothing written
    _claim(out, setup, force)
    with _locked(out):
        cases = library_cases(cb, speeds, alphas, res=res, solver=solver, field_points=np.column_stack([X.ravel(), Y.ravel()]),
                              surface_points=np.column_stack([surf.real, surf.imag]), nu=nu, rho=rho)
        if announce is not None:
            announce(len(cases))
        summary = run_sweep(cases, out, scheduler=scheduler, n_workers=n_workers, progress=progress)
        snaps, table = library_snapshots(out, [c.name for c in cases], body, grid, theta, rho)
    summary["table"] = table
    return snaps, summary


def _digest(a):
    import hashlib

    return hashlib.sha1(np.ascontiguousarray(a, dtype=float).tobytes()).hexdigest()[:16]


def library_snapshots(out_dir, names, body, grid, probe_theta, rho=1000.0):
    """The converged cases of a sweep directory as a snapshot set on a field grid.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        The sweep directory.
    names : sequence of str
        The cases wanted (missing or failed ones are left out).
    body : lateralline.bodies.Body
        The body (its inside is masked).
    grid : lateralline.flow.FieldGrid
        The field grid the cases were interpolated onto.
    probe_theta : numpy.ndarray, shape (S,)
        Surface parameters of the saved surface points [rad].
    rho : float
        Density [kg/m^3], recorded in the attributes.

    Returns
    -------
    snapshots : SnapshotSet
        ``speed`` [m/s], ``alpha`` [rad], ``u``, ``v``, ``p`` [Pa] on the
        grid's fluid points, ``probe_p`` [Pa] at ``probe_theta`` (zero probe
        velocity: no slip), attributes ``source``, ``body``, ``no_slip``,
        ``density_kg_m3``, ``cases`` (JSON: per case speed, alpha_deg,
        converged, cl, cd, cm, iterations) and ``not_converged``.
    table : list of dict
        One row per finished case, converged or not.

    Raises
    ------
    ModelFileError
        If no wanted case converged.
    """
    lib = load_library(out_dir)
    keep = np.isin(lib["name"], list(names))
    table = [{"name": str(n), "speed": float(q), "alpha_deg": float(a), "converged": bool(c), "cl": float(cl), "cd": float(cd),
              "cm": float(cm), "iterations": int(it), "reason": str(r)}
             for n, q, a, c, cl, cd, cm, it, r, k in zip(lib["name"], lib["speed"], lib["alpha_deg"], lib["converged"], lib["cl"],
                                                     lib["cd"], lib["cm"], lib["iterations"], lib["reason"], keep) if k]
    use = keep & lib["converged"]
    if not use.any():
        raise ModelFileError(f"{out_dir}: none of the {int(keep.sum())} finished cases converged; no snapshot set written")
    X, Y = np.meshgrid(grid.x, grid.y)
    u, v, p = (np.asarray(lib[k][use], dtype=float) for k in ("field_u", "field_v", "field_p"))
    mask = (~np.asarray(body.contains(X + 1j * Y), bool)).ravel() & np.all(np.isfinite(u) & np.isfinite(v) & np.isfinite(p), axis=0)
    probe_p = np.asarray(lib["surface_p"][use], dtype=float)
    attrs = {"source": f"OpenFOAM simpleFoam k-omega SST library ({Path(out_dir).name})", "body": str(body.name),
             "no_slip": True, "density_kg_m3": float(rho), "cases": json.dumps(table),
             "not_converged": " ".join(r["name"] for r in table if not r["converged"])}
    snaps = SnapshotSet(speed=lib["speed"][use], alpha=np.radians(lib["alpha_deg"][use]), x=grid.x, y=grid.y,
                        mask=mask.reshape(X.shape), u=u[:, mask], v=v[:, mask], p=p[:, mask],
                        probe_theta=np.asarray(probe_theta, dtype=float), probe_p=probe_p,
                        probe_z=np.asarray(body.surface_point(np.asarray(probe_theta, float)), complex), attrs=attrs)
    return snaps, table


def shipped_library(name="joukowski", converged_only=True):
    """A shipped viscous library (``lateralline/data/<name>_viscous_library.npz``) as a snapshot set.

    Parameters
    ----------
    name : {"joukowski", "naca0012"}
        The default Joukowski robot or the NACA 0012 of the same chord.
    converged_only : bool
        Leave out the cases marked not converged (default; their fields are a
        solver's last iterate, not a flow).

    Returns
    -------
    SnapshotSet
        ``speed`` [m/s], ``alpha`` [rad]; ``u``, ``v``, ``p`` [Pa] on the
        file's field grid (points inside the body or NaN in any case masked);
        ``probe_theta`` the file's ``surface_theta`` (its ``meta`` says what it
        is) with ``probe_p`` = ``surface_p`` [Pa] and ``probe_z``; attribute
        ``meta`` (the file's JSON). ``lateralline.io.save_snapshots`` writes
        it in our netCDF layout.

    Raises
    ------
    ConfigError
        If there is no such shipped library.
    """
    try:
        path = library_path(f"library:{name}_viscous")
    except ConfigError:
        raise ConfigError(f"no shipped viscous library {name!r}; there are: joukowski, naca0012") from None
    snaps = read_truth_library(path, converged_only=converged_only)  # the one reader of the CFD library layout
    snaps.attrs.update({"source": f"lateralline shipped viscous library {path.name}", "body": name})
    return snaps
