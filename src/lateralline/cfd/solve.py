"""One case end to end: mesh (or reuse one), write, run, check convergence, read back.

:func:`solve_steady` is what each task of a sweep runs; :func:`solve_transient`
runs (or continues) an unsteady laminar case and returns its limit-cycle
statistics.
"""

from __future__ import annotations

import shutil
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from lateralline.errors import ModelFileError

from .analysis import limit_cycle, read_force_coeffs, steady_convergence
from .case import SteadyRANS, write_case, write_control_dict
from .mesh import META, gmsh_mesh, read_mesh_meta, resolution
from .run import run_foam

__all__ = ["SteadyResult", "copy_mesh", "solve_steady", "solve_transient"]


@dataclass(frozen=True)
class SteadyResult:
    """Outcome of a steady case.

    Parameters
    ----------
    converged : bool
        See :func:`~lateralline.cfd.analysis.steady_convergence`.
    reason : str
        One-line reason.
    cl, cd, cm : float
        Final lift, drag and pitching-moment coefficients (wind axes).
    iterations : int
        Iterations run.
    wall_time : float
        Seconds for the whole case (mesh, solver, post-processing).
    cpu_time : float
        CPU seconds of the solver (its last ``ExecutionTime``).
    final_residuals : dict
        Last initial residual per field.
    """

    converged: bool
    reason: str
    cl: float
    cd: float
    cm: float
    iterations: int
    wall_time: float
    cpu_time: float
    final_residuals: dict

    def as_dict(self):
        """The result as a JSON-friendly dict.

        Returns
        -------
        dict
            Field name to value.
        """
        return asdict(self)


def copy_mesh(src_case, dst_case):
    """Copy a mesh (``constant/polyMesh``, its metadata and checkMesh log) into another case.

    Parameters
    ----------
    src_case : str or Path
        Meshed case.
    dst_case : str or Path
        Destination case (created).
    """
    src, dst = Path(src_case), Path(dst_case)
    if not (src / "constant" / "polyMesh" / "boundary").is_file():
        raise ModelFileError(f"{src}: no mesh to copy")
    (dst / "constant").mkdir(parents=True, exist_ok=True)
    if (dst / "constant" / "polyMesh").exists():
        shutil.rmtree(dst / "constant" / "polyMesh")
    shutil.copytree(src / "constant" / "polyMesh", dst / "constant" / "polyMesh")
    for name in (f"constant/{META}", "log.checkMesh", "constant/lateralline_geometry.npz"):
        if (src / name).is_file():
            shutil.copy2(src / name, dst / name)
    for d in ("system",):
        if (src / d).is_dir() and not (dst / d).exists():
            shutil.copytree(src / d, dst / d)


def solve_steady(case_dir, flow, solver=None, outline=None, length=None, sharp_te=False, res=None, mesh_from=None,
                 probes=None, cof_r=None, timeout=None):
    """Run one steady RANS case and judge its convergence.

    Parameters
    ----------
    case_dir : str or Path
        Case directory (created).
    flow : Flow
        Free stream and fluid.
    solver : SteadyRANS, optional
        Solver settings (default ``SteadyRANS()``).
    outline : array_like, optional
        Body outline [m] to mesh (complex (N,) or (N, 2)); not needed with
        ``mesh_from``.
    length : float, optional
        Characteristic length L [m] (with ``outline``).
    sharp_te : bool
        The body has a sharp trailing edge (with ``outline``).
    res : Resolution, optional
        Mesh resolution (with ``outline``; default ``resolution("medium")``).
    mesh_from : str or Path, optional
        A meshed case whose mesh is copied instead of meshing again.
    probes : ndarray, shape (M, 2), optional
        Surface points for ``patchProbes`` of p [m].
    cof_r : sequence of float, optional
        Moment reference point (x, y) [m].
    timeout : float, optional
        Seconds before the solver is killed.

    Returns
    -------
    SteadyResult
        Coefficients and the convergence verdict.
    """
    t0 = time.perf_counter()
    case = Path(case_dir)
    solver = SteadyRANS() if solver is None else solver
    if mesh_from is not None:
        copy_mesh(mesh_from, case)
    else:
        if outline is None or length is None:
            raise ModelFileError("solve_steady needs an outline and its length, or mesh_from")
        gmsh_mesh(case, outline, length, sharp_te, resolution("medium") if res is None else res)
    write_case(case, flow, solver, probes=probes, cof_r=cof_r)

    def settled():
        try:
            c = read_force_coeffs(case)
        except ModelFileError:
            return False
        cl, cd = c["Cl"], c["Cd"]
        if len(cl) < max(solver.min_iterations, solver.stop_window):
            return False
        w = slice(-solver.stop_window, None)
        tol = solver.stop_tol
        return bool(np.ptp(cl[w]) <= tol * max(0.1, abs(cl[-1])) and np.ptp(cd[w]) <= tol * max(0.1, abs(cd[-1])))

    log = run_foam(solver.application, case, timeout=timeout, monitor=settled if solver.stop_tol > 0 else None)
    coeffs = read_force_coeffs(case)
    verdict = steady_convergence(log, coeffs)
    return SteadyResult(verdict.converged, verdict.reason, float(coeffs["Cl"][-1]), float(coeffs["Cd"][-1]),
                        float(coeffs["Cm"][-1]), verdict.iterations, time.perf_counter() - t0, _cpu(log),
                        verdict.final_residuals)


def _cpu(log):
    import re

    m = re.findall(r"ExecutionTime = ([-+\deE.]+) s", log)
    return float(m[-1]) if m else float("nan")


def solve_transient(case_dir, flow, solver, probes=None, cof_r=None, initial_velocity=None, restart=False,
                    end_time=None, write_interval=None, t_stats=None, timeout=None, n_procs=1):
    """Run (or continue) an unsteady laminar case on an existing mesh; limit-cycle statistics.

    Parameters
    ----------
    case_dir : str or Path
        Meshed case.
    flow : Flow
        Free stream and fluid.
    solver : TransientLaminar
        Time-stepping settings.
    probes : ndarray, shape (M, 2), optional
        Surface points [m] for ``patchProbes`` of p.
    cof_r : sequence of float, optional
        Moment reference point (x, y) [m].
    initial_velocity : callable, optional
        ``f(x, y) -> (n, 2)`` initial velocity at the cell centres (e.g. a
        perturbed start); ignored on restart.
    restart : bool
        Continue from the latest time instead of writing the case afresh.
    end_time : float, optional
        End time of this run [s] (default ``solver.end_time``).
    write_interval : float, optional
        Field output interval of this run [s].
    t_stats : float, optional
        Start of the window for the limit-cycle statistics [s] (default:
        the second half of the run); no statistics if the run is too short.
    timeout : float, optional
        Seconds before the solver is killed.
    n_procs : int
        MPI processes (``decomposePar`` + ``mpirun``; needs ``mpirun``).

    Returns
    -------
    dict
        ``wall_time`` [s], ``cpu_time`` (solver CPU seconds), ``steps``, ``max_courant`` (largest Courant
        number in the log), force history ``coeffs`` and, if possible,
        ``limit_cycle`` (:class:`~lateralline.cfd.analysis.LimitCycle`)
        or ``limit_cycle_error``.
    """
    t0 = time.perf_counter()
    case = Path(case_dir)
    end = solver.end_time if end_time is None else end_time
    if not restart:
        write_case(case, flow, solver, probes=probes, cof_r=cof_r)
        if initial_velocity is not None:
            from .read import _geometry

            geo = _geometry(case)
            write_case(case, flow, solver, probes=probes, cof_r=cof_r, initial_velocity=initial_velocity(geo["x"], geo["y"]))
    write_control_dict(case, flow, solver, probes=probes, cof_r=cof_r, start="latestTime" if restart else "startTime",
                       end_time=end, write_interval=write_interval)
    log_name = f"log.{solver.application}" + (".restart" if restart else "")  # keep the first run's log
    if n_procs > 1:
        from .foamdict import write_foam_dict

        write_foam_dict(case / "system" / "decomposeParDict", "decomposeParDict",
                        {"numberOfSubdomains": int(n_procs), "method": "scotch"}, location="system")
        run_foam("decomposePar", case, ["-force", "-latestTime"])
        _mpirun(solver.application, case, n_procs, timeout, log_name)
        run_foam("reconstructPar", case, ["-newTimes"])
        for d in case.glob("processor*"):
            shutil.rmtree(d)
        log = (case / log_name).read_text(errors="replace")
    else:
        log = run_foam(solver.application, case, timeout=timeout, log_name=log_name)
    coeffs = read_force_coeffs(case)
    import re

    cos = [float(x) for x in re.findall(r"Courant Number mean: [-+\deE.]+ max: ([-+\deE.]+)", log)]
    out = {"wall_time": time.perf_counter() - t0, "cpu_time": _cpu(log), "steps": log.count("\nTime = "),
           "max_courant": max(cos) if cos else np.nan, "coeffs": coeffs}
    meta = read_mesh_meta(case)
    t = coeffs["time"]
    try:
        out["limit_cycle"] = limit_cycle(t, coeffs["Cl"], coeffs["Cd"], meta["length"], flow.speed,
                                         t_min=0.5 * (t[0] + t[-1]) if t_stats is None else t_stats)
    except ModelFileError as exc:
        out["limit_cycle_error"] = str(exc)
    return out


def _mpirun(app, case, n, timeout, log_name):
    import subprocess

    from .run import OpenFOAMError, fatal_message, foam_env

    exe = shutil.which("mpirun")
    if exe is None:
        raise OpenFOAMError("mpirun not found: run with n_procs=1 or install openmpi-bin")
    logf = case / log_name
    env = foam_env()
    with open(logf, "w") as fh:
        proc = subprocess.run([exe, "--allow-run-as-root", "--oversubscribe", "-np", str(n), app, "-parallel", "-case", str(case.resolve())],
                              stdout=fh, stderr=subprocess.STDOUT, env=env, timeout=timeout)
    if proc.returncode != 0:
        raise OpenFOAMError(f"{app} (mpirun -np {n}) failed on {case}: {fatal_message(logf.read_text(errors='replace'))}")
