"""Running OpenFOAM tools: environment, subprocess calls, logs, atomic writes.

OpenFOAM is optional: nothing here is needed to import lateralline, and a
missing installation is reported as one :class:`~lateralline.errors.ConfigError`
line saying how to install it.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np

from lateralline.errors import ConfigError, LateralLineError
from lateralline.io.files import write_text

__all__ = [
    "OpenFOAMError",
    "INSTALL_HINT",
    "foam_env",
    "require_openfoam",
    "run_foam",
    "request_stop",
    "parse_residuals",
    "fatal_message",
    "missing_requirements",
]

INSTALL_HINT = "install with: apt-get install -y openfoam"
_DEFAULT_ENV = {"FOAM_ETC": "/usr/share/openfoam/etc", "WM_PROJECT_DIR": "/usr/share/openfoam"}


class OpenFOAMError(LateralLineError, RuntimeError):
    """An OpenFOAM tool stopped with an error (its one-line reason and the log file)."""


def foam_env(base=None):
    """Environment for OpenFOAM commands of the Debian package.

    Parameters
    ----------
    base : mapping, optional
        Starting environment (default ``os.environ``); ``FOAM_ETC`` and
        ``WM_PROJECT_DIR`` are added unless already set, one thread per BLAS.

    Returns
    -------
    dict
        The environment.
    """
    env = dict(os.environ if base is None else base)
    for k, v in _DEFAULT_ENV.items():
        env.setdefault(k, v)
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


def require_openfoam(tools=("blockMesh", "simpleFoam", "pimpleFoam", "checkMesh", "gmshToFoam", "postProcess"), env=None):
    """Check that OpenFOAM's tools are on the PATH and can start.

    Parameters
    ----------
    tools : sequence of str
        Executables needed.
    env : mapping, optional
        Environment to look in (default :func:`foam_env`).

    Raises
    ------
    ConfigError
        A tool is missing or its etc directory does not exist (one line, with
        the install command).
    """
    env = foam_env() if env is None else env
    for tool in tools:
        if shutil.which(tool, path=env.get("PATH", "")) is None:
            raise ConfigError(f"OpenFOAM not found: no {tool!r} on the PATH; {INSTALL_HINT}")
    etc = Path(env.get("FOAM_ETC", ""))
    if not (etc / "controlDict").is_file():
        raise ConfigError(f"OpenFOAM etc directory {str(etc)!r} (FOAM_ETC) has no controlDict; {INSTALL_HINT}")


def missing_requirements():
    """What a CFD run needs and this machine lacks, each with how to install it.

    Returns
    -------
    list of str
        E.g. ``"OpenFOAM (apt-get install -y openfoam)"``; empty when
        OpenFOAM, gmsh, foamlib and dask.distributed are all there.
    """
    import importlib.util

    out = []
    try:
        require_openfoam()
    except ConfigError:
        out.append("OpenFOAM (apt-get install -y openfoam)")
    for mod, pip in (("gmsh", "gmsh"), ("foamlib", "foamlib"), ("distributed", "dask[distributed]")):
        if importlib.util.find_spec(mod) is None:
            out.append(f"{mod} (pip install '{pip}', or pip install 'lateralline[cfd]')")
    return out


def fatal_message(text):
    """One-line reason of an OpenFOAM failure, from its log text.

    Parameters
    ----------
    text : str
        Standard output and error of the tool.

    Returns
    -------
    str
        The first lines after ``FOAM FATAL ...ERROR`` joined into one line, or
        the last non-empty log line.
    """
    m = re.search(r"FOAM FATAL (?:IO )?ERROR:?\s*(?:\(openfoam-\d+\))?\s*\n(.*?)(?:\n\s*\n|From function|$)", text, re.S)
    if m and m.group(1).strip():
        return " ".join(m.group(1).split())[:300]
    if "Floating point exception" in text or "sigFpe" in text:
        return "floating point exception (the solution diverged)"
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    return lines[-1][:300] if lines else "no output"


def request_stop(case_dir):
    """Ask a running solver to write its fields and stop (``stopAt writeNow`` in its controlDict).

    The case must have ``runTimeModifiable true``.

    Parameters
    ----------
    case_dir : str or Path
        The case.
    """
    import time

    cd = Path(case_dir) / "system" / "controlDict"
    text = cd.read_text()
    write_text(cd, re.sub(r"\bstopAt\s+\w+;", "stopAt          writeNow;", text, count=1))
    # OpenFOAM ignores changes within fileModificationSkew (10 s) of the time it last read the file: date it ahead
    future = time.time() + 30.0
    os.utime(cd, (future, future))


def run_foam(tool, case_dir, args=(), log_name=None, timeout=None, env=None, check=True, monitor=None, poll=2.0):
    """Run one OpenFOAM tool on a case and keep its log.

    Parameters
    ----------
    tool : str
        Executable (``"simpleFoam"``, ``"checkMesh"``...).
    case_dir : str or Path
        The case; the tool runs with ``-case case_dir``.
    args : sequence of str
        Extra arguments.
    log_name : str, optional
        Log file name in the case (default ``log.<tool>``).
    timeout : float, optional
        Seconds before the tool is killed.
    env : mapping, optional
        Environment (default :func:`foam_env`).
    check : bool
        Raise on a non-zero exit status.
    monitor : callable, optional
        Called every ``poll`` seconds while the tool runs; when it returns
        True the tool is asked to write and stop (:func:`request_stop`).
    poll : float
        Seconds between monitor calls.

    Returns
    -------
    str
        The combined standard output and error.

    Raises
    ------
    ConfigError
        OpenFOAM is not installed.
    OpenFOAMError
        The tool failed (with ``check``) or timed out.
    """
    env = foam_env() if env is None else env
    exe = shutil.which(tool, path=env.get("PATH", ""))
    if exe is None:
        raise ConfigError(f"OpenFOAM not found: no {tool!r} on the PATH; {INSTALL_HINT}")
    case_dir = Path(case_dir).resolve()
    log = case_dir / (log_name or f"log.{tool}")
    env = {**env, "PWD": str(case_dir)}
    import time

    t_end = None if timeout is None else time.monotonic() + timeout
    stopped = False
    with open(log, "w") as fh:
        proc = subprocess.Popen([exe, "-case", str(case_dir), *map(str, args)], stdout=fh, stderr=subprocess.STDOUT,
                                env=env, cwd=str(case_dir), preexec_fn=_die_with_parent)
        try:
            while True:
                wait = poll if monitor is not None else None
                if t_end is not None:
                    wait = max(0.0, min(wait if wait is not None else 1e9, t_end - time.monotonic()))
                try:
                    proc.wait(timeout=wait)
                    break
                except subprocess.TimeoutExpired:
                    if t_end is not None and time.monotonic() >= t_end:
                        proc.kill()
                        proc.wait()
                        raise OpenFOAMError(f"{tool} on {case_dir} did not finish within {timeout:g} s (log {log})") from None
                    if monitor is not None and (stopped or monitor()):
                        if not stopped or time.monotonic() - stopped > 15.0:  # (again, if it was not taken)
                            request_stop(case_dir)
                            stopped = time.monotonic()
        except BaseException:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            raise
    text = log.read_text(errors="replace")
    if check and proc.returncode != 0:
        raise OpenFOAMError(f"{tool} failed on {case_dir}: {fatal_message(text)} (log {log})")
    return text


def _resolve_prctl():
    try:
        import ctypes

        return ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None


_PRCTL = _resolve_prctl()  # resolved here, not in the forked child (no dlopen between fork and exec)


def _die_with_parent():
    """In the child: SIGKILL when the parent dies, so a killed sweep worker leaves no solver running (Linux)."""
    if _PRCTL is not None:
        _PRCTL(1, 9)  # prctl(PR_SET_PDEATHSIG, SIGKILL)


_RES = re.compile(r"Solving for (\w+), Initial residual = ([-+\deE.naifNAIF]+), Final residual = ([-+\deE.naifNAIF]+), No Iterations (\d+)")
_TIME = re.compile(r"^Time = ([-+\deE.]+)\s*$", re.M)


def parse_residuals(text):
    """Initial residual of every solved field at every time step of a solver log.

    Parameters
    ----------
    text : str
        The solver log.

    Returns
    -------
    times : ndarray, shape (T,)
        Time (or iteration) of each step.
    residuals : dict of str to ndarray, shape (T,)
        First initial residual of each field in each step (NaN if the field
        was not solved in that step).
    """
    chunks = _TIME.split(text)
    times, rows = [], []
    for i in range(1, len(chunks) - 1, 2):
        first = {}
        for m in _RES.finditer(chunks[i + 1]):
            first.setdefault(m.group(1), float(m.group(2)))
        times.append(float(chunks[i]))
        rows.append(first)
    fields = sorted({k for r in rows for k in r})
    res = {f: np.array([r.get(f, np.nan) for r in rows]) for f in fields}
    return np.array(times), res
