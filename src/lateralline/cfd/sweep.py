"""A library of steady cases over (Q, alpha) as a resumable, parallel sweep on dask.distributed.

Layout of the output directory::

    out_dir/
      meshes/<key>/          one mesh per (outline, resolution), made once by the caller's process
      cases/<name>/done.json atomic record of a finished case (converged flag, forces, wall time...)
      cases/<name>/result.npz  its arrays (fields on the field points, wall and surface pressure)
      cases/<name>/failed.json a case that failed twice (retried on the next run)

Each case is one task (a local cluster of one single-threaded worker process
per core by default, or an existing cluster by address). A case with a
``done.json`` is never recomputed; an interrupted sweep picks up where it
stopped; a failed case is retried once, then reported.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import re
import shutil
import socket
import sys
import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from lateralline.errors import ConfigError, LateralLineError, ModelFileError

from ..io.files import write_bytes, write_json, write_npz
from .case import Flow, SteadyRANS
from .mesh import Resolution, gmsh_mesh, resolution
from .run import require_openfoam

__all__ = ["BodyOutline", "CaseSpec", "library_cases", "run_sweep", "check_scheduler", "load_library"]

_FATAL_IO = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.ENOTDIR}


@dataclass(frozen=True, eq=False)
class BodyOutline:
    """A body for the CFD: outline, characteristic length, trailing edge.

    Parameters
    ----------
    outline : ndarray, shape (N, 2)
        Closed counter-clockwise outline [m] (body frame, x head to tail).
    length : float
        Chord or diameter L [m].
    sharp_te : bool
        Sharp trailing edge at the largest-x vertex.
    name : str
        Name for messages and records.
    """

    outline: np.ndarray
    length: float
    sharp_te: bool = False
    name: str = "body"

    def key(self, res):
        """Hash of the outline, length, trailing-edge flag and mesh resolution.

        Parameters
        ----------
        res : Resolution
            Mesh resolution.

        Returns
        -------
        str
            16 hex digits naming the mesh directory.
        """
        h = hashlib.sha1(np.ascontiguousarray(self.outline, dtype=float).tobytes())
        h.update(json.dumps([float(self.length), bool(self.sharp_te), asdict(res)], sort_keys=True).encode())
        return h.hexdigest()[:16]


@dataclass(frozen=True, eq=False)
class CaseSpec:
    """One steady case of a sweep.

    Parameters
    ----------
    name : str
        Unique directory name of the case.
    body : BodyOutline
        The body.
    flow : Flow
        Free stream (Q, alpha) and fluid.
    res : Resolution
        Mesh resolution.
    solver : SteadyRANS
        Solver settings.
    field_points : ndarray, shape (P, 2), optional
        Points [m] where U and p are interpolated and saved.
    surface_points : ndarray, shape (M, 2), optional
        Surface points [m] where the wall pressure is interpolated and saved.
    keep_case : bool
        Keep the OpenFOAM case directory (default: removed once its results
        are extracted).
    timeout : float, optional
        Seconds before the solver is killed.
    """

    name: str
    body: BodyOutline
    flow: Flow
    res: Resolution = field(default_factory=resolution)
    solver: SteadyRANS = field(default_factory=SteadyRANS)
    field_points: np.ndarray | None = None
    surface_points: np.ndarray | None = None
    keep_case: bool = False
    timeout: float | None = None


def library_cases(body, speeds, alphas_deg, res=None, solver=None, field_points=None, surface_points=None, nu=1.0e-6,
                  rho=1000.0, keep_case=False, timeout=None):
    """Every (Q, alpha) combination as a list of :class:`CaseSpec`.

    Parameters
    ----------
    body : BodyOutline
        The body.
    speeds : sequence of float
        Free-stream speeds [m/s].
    alphas_deg : sequence of float
        Angles of attack [deg].
    res : Resolution, optional
        Mesh resolution (default ``resolution("medium")``).
    solver : SteadyRANS, optional
        Solver settings.
    field_points : ndarray, shape (P, 2), optional
        Field points [m].
    surface_points : ndarray, shape (M, 2), optional
        Surface points [m].
    nu : float
        Kinematic viscosity [m^2/s].
    rho : float
        Density [kg/m^3].
    keep_case : bool
        Keep each OpenFOAM case directory.
    timeout : float, optional
        Solver timeout per case [s].

    Returns
    -------
    list of CaseSpec
        Named ``Q0.300_a+04.0``.
    """
    res = resolution("medium") if res is None else res
    solver = SteadyRANS() if solver is None else solver
    return [CaseSpec(f"Q{q:.3f}_a{a:+05.1f}", body, Flow(float(q), float(a), nu=nu, rho=rho), res, solver, field_points,
                     surface_points, keep_case, timeout)
            for q in speeds for a in alphas_deg]


def _one_line(exc):
    msg = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {msg}"[:400]


def run_case(spec, out_dir, mesh_dir, attempt=1):
    """Run one case of a sweep and write its result and atomic done record (the task a worker runs).

    Parameters
    ----------
    spec : CaseSpec
        The case.
    out_dir : str or Path
        Sweep output directory.
    mesh_dir : str or Path
        Meshed case to copy the mesh from.
    attempt : int
        1 for the first try, 2 for the retry.

    Returns
    -------
    dict
        ``status`` ("done", "failed" or "fatal-io"), ``name``, and the done
        record or the one-line ``error``.
    """
    from .read import PointInterpolator, read_fields, wall_values_at
    from .solve import solve_steady

    cdir = Path(out_dir) / "cases" / spec.name
    work = cdir / "case"
    t0 = time.time()
    try:
        cdir.mkdir(parents=True, exist_ok=True)
        if work.exists():
            shutil.rmtree(work)
        res = solve_steady(work, spec.flow, spec.solver, mesh_from=mesh_dir, probes=None, timeout=spec.timeout)
        f = read_fields(work)
        arrays = {"wall_x": f.wall_x, "wall_y": f.wall_y, "wall_p": f.wall_p, "wall_nodes": f.wall_nodes}
        if spec.field_points is not None:
            fp = np.asarray(spec.field_points, dtype=float).reshape(-1, 2)
            ip = PointInterpolator(f, fp[:, 0], fp[:, 1])
            arrays.update(field_u=ip(f.u), field_v=ip(f.v), field_p=ip(f.p, f.wall_p))
        if spec.surface_points is not None:
            arrays["surface_p"] = wall_values_at(f.wall_nodes, f.wall_p, spec.surface_points)
        write_npz(cdir / "result.npz", **{k: np.asarray(v, dtype=np.float32) for k, v in arrays.items()})
        record = {"name": spec.name, "speed": spec.flow.speed, "alpha_deg": spec.flow.alpha_deg, "nu": spec.flow.nu,
                  "rho": spec.flow.rho, "reynolds": spec.flow.reynolds(spec.body.length), **res.as_dict(),
                  "attempt": attempt, "finished_at": time.time(), "host": socket.gethostname(), "pid": os.getpid(),
                  "result": "result.npz"}
        if not spec.keep_case:
            shutil.rmtree(work, ignore_errors=True)
        write_json(cdir / "done.json", record)
        return {"status": "done", "name": spec.name, "record": record}
    except OSError as exc:
        status = "fatal-io" if exc.errno in _FATAL_IO else "failed"
        return {"status": status, "name": spec.name, "error": _one_line(exc), "seconds": time.time() - t0}
    except LateralLineError as exc:
        return {"status": "failed", "name": spec.name, "error": _one_line(exc), "seconds": time.time() - t0}
    except Exception as exc:  # a worker must report, not die
        tb = traceback.format_exc(limit=3).splitlines()[-1]
        return {"status": "failed", "name": spec.name, "error": f"{_one_line(exc)} ({tb})", "seconds": time.time() - t0}


def _check_writable(out):
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".write_test_{os.getpid()}"
        write_bytes(probe, b"ok")
        probe.unlink()
    except OSError as exc:
        raise ConfigError(f"output directory {str(out)!r} is not writable: {exc.strerror or exc}") from None


def _read_done(cdir):
    p = cdir / "done.json"
    if not p.is_file() or not (cdir / "result.npz").is_file():
        return None
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError):
        return None


def _printer(state):
    print(f"cfd sweep: {state['done']}/{state['total']} done, {state['running']} running, {state['failed']} failed"
          + (f"  [{state['last']}]" if state.get("last") else ""), file=sys.stderr, flush=True)


def _connect(scheduler, n_workers, timeout):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ConfigError("dask.distributed is not installed; install with: pip install 'lateralline[cfd]' "
                          "(or pip install 'dask[distributed]')") from None
    import logging

    if scheduler is None:
        n = n_workers or os.cpu_count() or 1
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                               silence_logs=logging.ERROR)
        return Client(cluster), cluster
    try:
        return Client(scheduler, timeout=timeout), None
    except (OSError, TimeoutError) as exc:
        raise ConfigError(f"Dask scheduler at {scheduler!r} did not answer within {timeout:g} s ({type(exc).__name__})") from None


def check_scheduler(scheduler, timeout=5.0):
    """Check that a remote Dask scheduler answers, before anything is written or meshed.

    Parameters
    ----------
    scheduler : str or None
        Scheduler address (``tcp://host:8786``); None (a local cluster) and
        ``"serial"`` need no check.
    timeout : float
        Seconds to wait for the scheduler [s].

    Raises
    ------
    ConfigError
        If dask.distributed is missing or the scheduler does not answer.
    """
    if scheduler is None or scheduler == "serial":
        return
    _check_address(scheduler)
    client, _ = _connect(scheduler, None, timeout)
    client.close()


def _check_address(scheduler):
    """Refuse in one line an address that is not ``tcp://host:port`` (other schemes need set-up this command does not do)."""
    m = re.fullmatch(r"tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.\-]+):(\d{1,5})", str(scheduler))
    if m is None or not 0 < int(m.group(2)) < 65536:
        raise ConfigError(f"--scheduler {str(scheduler)!r} is not an address tcp://HOST:PORT (an IPv6 host in brackets, "
                          "tcp://[::1]:8786); other schemes (tls, ucx, inproc) are not supported")


def run_sweep(cases, out_dir, scheduler=None, n_workers=None, progress=True, connect_timeout=5.0):
    """Run every case not yet done, in parallel, resumably.

    Parameters
    ----------
    cases : sequence of CaseSpec
        The cases (unique names).
    out_dir : str or Path
        Output directory (created).
    scheduler : str, optional
        ``None``: a local cluster; ``"serial"``: in this process, one after
        the other (no dask); else the address of a running Dask scheduler
        (``"tcp://host:8786"``).
    n_workers : int, optional
        Workers of the local cluster (default one per core).
    progress : bool or callable
        True: one line per finished case on stderr; a callable receives a
        dict ``total, done, running, failed, last``; False: silent.
    connect_timeout : float
        Seconds to wait for a remote scheduler.

    Returns
    -------
    dict
        ``done`` (names finished now or before), ``skipped`` (already done
        when called), ``ran`` (finished in this call), ``failed`` (name to
        error), ``not_converged`` (names), ``wall_time`` [s].

    Raises
    ------
    ConfigError
        Unwritable output directory, full disk, missing OpenFOAM / gmsh /
        dask, a scheduler that does not answer.
    GeometryError
        A body cannot be meshed.
    """
    t_start = time.perf_counter()
    cases = list(cases)
    names = [c.name for c in cases]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ConfigError(f"case names must be unique; repeated: {dup[:5]}")
    out = Path(out_dir)
    _check_writable(out)
    report = progress if callable(progress) else (_printer if progress else (lambda s: None))
    done = {c.name: r for c in cases if (r := _read_done(out / "cases" / c.name)) is not None}
    skipped = sorted(done)
    todo = [c for c in cases if c.name not in done]
    state = {"total": len(cases), "done": len(done), "running": 0, "failed": 0, "last": ""}
    failed, ran = {}, []
    if todo:
        require_openfoam()
        meshes = {}
        for c in todo:
            key = c.body.key(c.res)
            if key not in meshes:
                mdir = out / "meshes" / key
                if not (mdir / "mesh.json").is_file():
                    try:
                        info = gmsh_mesh(mdir, c.body.outline, c.body.length, c.body.sharp_te, c.res, name=c.body.name)
                    except OSError as exc:
                        raise ConfigError(f"cannot write the mesh under {str(mdir)!r}: {exc.strerror or exc}") from None
                    write_json(mdir / "mesh.json", {**asdict(info), "body": c.body.name})
                meshes[key] = mdir
        mesh_of = {c.name: meshes[c.body.key(c.res)] for c in todo}
        attempts = {c.name: 1 for c in todo}
        by_name = {c.name: c for c in todo}

        def handle(r):
            name = r["name"]
            if r["status"] == "done":
                done[name] = r["record"]
                ran.append(name)
                state["done"] += 1
                state["last"] = f"{name}: {'converged' if r['record']['converged'] else 'NOT converged'}"
                return None
            if r["status"] == "fatal-io":
                raise ConfigError(f"cannot write results of {name} under {str(out)!r}: {r['error']}; "
                                  f"{len(done)} finished cases kept")
            if attempts[name] < 2:
                attempts[name] += 1
                state["last"] = f"{name}: failed ({r['error']}), retrying"
                return name
            failed[name] = r["error"]
            state["failed"] += 1
            state["last"] = f"{name}: failed twice: {r['error']}"
            write_json(out / "cases" / name / "failed.json", {"name": name, "error": r["error"], "at": time.time()})
            return None

        if scheduler == "serial":
            queue = list(todo)
            while queue:
                c = queue.pop(0)
                state["running"] = 1
                retry = handle(run_case(c, out, mesh_of[c.name], attempts[c.name]))
                state["running"] = 0
                report(dict(state))
                if retry:
                    queue.insert(0, by_name[retry])
        else:
            client, cluster = _connect(scheduler, n_workers, connect_timeout)
            try:
                from distributed import as_completed

                futs = [client.submit(run_case, c, str(out), str(mesh_of[c.name]), 1, key=f"cfd-{c.name}-1", pure=False)
                        for c in todo]
                n_slots = sum(client.nthreads().values()) or 1
                pending = len(futs)
                ac = as_completed(futs)
                for fut in ac:
                    pending -= 1
                    try:
                        r = fut.result()
                    except Exception as exc:  # worker died, cancelled...
                        r = {"status": "failed", "name": fut.key.split("-", 1)[1].rsplit("-", 1)[0], "error": _one_line(exc)}
                    retry = handle(r)
                    if retry:
                        c = by_name[retry]
                        ac.add(client.submit(run_case, c, str(out), str(mesh_of[c.name]), attempts[retry],
                                             key=f"cfd-{c.name}-{attempts[retry]}", pure=False))
                        pending += 1
                    state["running"] = min(pending, n_slots)
                    report(dict(state))
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
    return {"done": sorted(done), "skipped": skipped, "ran": ran, "failed": failed,
            "not_converged": sorted(n for n, r in done.items() if not r.get("converged", False)),
            "wall_time": time.perf_counter() - t_start}


def load_library(out_dir, converged_only=False):
    """Finished cases of a sweep as plain arrays, sorted by speed then angle.

    Parameters
    ----------
    out_dir : str or Path
        Sweep output directory.
    converged_only : bool
        Leave out cases marked ``converged = False``.

    Returns
    -------
    dict of str to ndarray
        ``name`` (n,), ``speed`` (n,) [m/s], ``alpha_deg`` (n,), ``converged``
        (n,) bool, ``cl``, ``cd``, ``cm``, ``iterations``, ``wall_time`` [s],
        ``cpu_time`` (solver CPU seconds), ``finished_at`` (Unix time) (n,), and the stacked result arrays of the cases (e.g. ``field_u``
        (n, P) [m/s], ``field_p`` (n, P) [Pa], ``surface_p`` (n, M) [Pa],
        ``wall_p`` (n, m) [Pa] when every case has the same wall), plus
        ``reason`` (n,) strings.

    Raises
    ------
    ModelFileError
        No finished case in the directory.
    """
    root = Path(out_dir) / "cases"
    recs = []
    for cdir in sorted(root.glob("*")) if root.is_dir() else []:
        r = _read_done(cdir)
        if r is not None and (r.get("converged") or not converged_only):
            recs.append((r, cdir))
    if not recs:
        raise ModelFileError(f"{out_dir}: no finished CFD case (no cases/*/done.json)")
    recs.sort(key=lambda rc: (rc[0]["speed"], rc[0]["alpha_deg"]))
    out = {"name": np.array([r["name"] for r, _ in recs]), "reason": np.array([r["reason"] for r, _ in recs])}
    for k, dt in (("speed", float), ("alpha_deg", float), ("converged", bool), ("cl", float), ("cd", float), ("cm", float),
                  ("iterations", int), ("wall_time", float), ("cpu_time", float), ("finished_at", float),
                  ("reynolds", float)):
        out[k] = np.array([r.get(k, np.nan) for r, _ in recs], dtype=dt)
    arrays = {}
    for _, cdir in recs:
        with np.load(cdir / "result.npz", allow_pickle=False) as z:
            for k in z.files:
                arrays.setdefault(k, []).append(z[k])
    for k, lst in arrays.items():
        if len(lst) == len(recs) and len({a.shape for a in lst}) == 1:
            out[k] = np.stack(lst)
    return out
