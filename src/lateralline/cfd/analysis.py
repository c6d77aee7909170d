"""Force coefficients, convergence of steady runs and limit-cycle statistics of unsteady ones."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lateralline.errors import ModelFileError

from .run import parse_residuals

__all__ = ["stitch_restarts", "read_force_coeffs", "SteadyConvergence", "steady_convergence", "LimitCycle", "limit_cycle"]


def stitch_restarts(chunks):
    """One time series from the files of a function object's restarts.

    Parameters
    ----------
    chunks : list of (float, float, ndarray)
        Per file: its first time, its modification time and its rows
        ``(time, values...)``.

    Returns
    -------
    ndarray, shape (T, k)
        The rows by time; a restart supersedes what was written from its
        start time on.
    """
    chunks = sorted(chunks, key=lambda c: (c[0], c[1]))
    data = chunks[0][2]
    for start, _, d in chunks[1:]:
        data = np.vstack([data[data[:, 0] < start], d])
    return data


def read_force_coeffs(case_dir, name="forceCoeffs"):
    """Force-coefficient history of a case (restarts concatenated, overlapping times dropped).

    Parameters
    ----------
    case_dir : str or Path
        The case; its ``postProcessing/<name>/<start time>/coefficient.dat``
        files are read (one per restart).
    name : str
        Name of the ``forceCoeffs`` function object in ``system/controlDict``.

    Returns
    -------
    dict of str to ndarray, shape (T,)
        ``time``, ``Cd``, ``Cl``, ``Cm`` (pitching moment, nose-up positive
        about the reference point) and every other column by its header name.

    Raises
    ------
    ModelFileError
        No output or an unreadable file.
    """
    base = Path(case_dir) / "postProcessing" / name
    starts = sorted((float(d.name), d) for d in base.glob("*") if d.is_dir()) if base.is_dir() else []
    files = [f for _, d in starts for f in sorted(d.glob("coefficient*.dat")) + sorted(d.glob("forceCoeffs*.dat"))]
    cols, chunks = None, []
    for f in files:
        text = f.read_text()
        heads = [ln for ln in text.splitlines() if ln.startswith("#") and "Time" in ln]
        if not heads:
            raise ModelFileError(f"{f}: no column header")
        cols = re.split(r"\s+", heads[-1].lstrip("#").strip())
        try:
            data = np.loadtxt(f, comments="#", ndmin=2)
        except ValueError as exc:
            raise ModelFileError(f"{f}: unreadable force coefficients: {exc}") from None
        if data.size == 0:
            continue
        chunks.append((data[0, 0], f.stat().st_mtime, data))
    if not chunks:
        raise ModelFileError(f"{case_dir}: force-coefficient files are empty")
    data = stitch_restarts(chunks)
    out = {("time" if c == "Time" else c): data[:, i] for i, c in enumerate(cols[: data.shape[1]])}
    if "CmPitch" in out:
        out["Cm"] = out["CmPitch"]
    return out


@dataclass(frozen=True)
class SteadyConvergence:
    """Verdict on a steady run.

    Parameters
    ----------
    converged : bool
        Residuals below target and force coefficients settled.
    reason : str
        Why (or why not), one line.
    iterations : int
        Iterations run.
    final_residuals : dict
        Last initial residual per field.
    cl_range, cd_range : float
        Spread (max - min) of CL and CD over the settling window.
    """

    converged: bool
    reason: str
    iterations: int
    final_residuals: dict
    cl_range: float
    cd_range: float


def steady_convergence(log_text, coeffs, window=200, force_tol=5e-3, residual_tol=1e-3):
    """Decide whether a steady RANS run converged.

    Converged means both: ``simpleFoam`` reached its residual targets (it
    prints "SIMPLE solution converged") or every field's last initial residual
    is below ``residual_tol``; and over the last ``window`` iterations CL and
    CD vary by less than ``force_tol * max(0.1, |C|)`` (relative, with a
    floor for coefficients near zero).

    Parameters
    ----------
    log_text : str
        The solver log.
    coeffs : dict
        Output of :func:`read_force_coeffs`.
    window : int
        Iterations over which the force coefficients must have settled (at
        most a quarter of the run, at least 20).
    force_tol : float
        Tolerance on the spread of CL and CD over the window.
    residual_tol : float
        Largest acceptable final initial residual when the solver did not
        meet its own targets.

    Returns
    -------
    SteadyConvergence
        The verdict and the numbers behind it.
    """
    times, res = parse_residuals(log_text)
    final = {k: float(v[np.isfinite(v)][-1]) for k, v in res.items() if np.any(np.isfinite(v))}
    n = len(times)
    reached = "SIMPLE solution converged" in log_text
    cl, cd = coeffs["Cl"], coeffs["Cd"]
    if not np.all(np.isfinite(cl)) or not np.all(np.isfinite(cd)) or n == 0:
        return SteadyConvergence(False, "non-finite force coefficients or no iterations (diverged)", n, final, np.nan, np.nan)
    window = min(window, max(20, len(cl) // 4))
    w = min(window, len(cl))
    clr, cdr = float(np.ptp(cl[-w:])), float(np.ptp(cd[-w:]))
    settled = clr <= force_tol * max(0.1, abs(cl[-1])) and cdr <= force_tol * max(0.1, abs(cd[-1]))
    worst = max(final, key=final.get) if final else "?"
    res_ok = reached or (final and final[worst] < residual_tol)
    if len(cl) < window and not reached:
        return SteadyConvergence(False, f"only {len(cl)} iterations (< settling window {window})", n, final, clr, cdr)
    if not res_ok:
        return SteadyConvergence(False, f"residual of {worst} still {final[worst]:.2g} after {n} iterations", n, final, clr, cdr)
    if not settled:
        return SteadyConvergence(False, f"force coefficients not settled: CL varies by {clr:.2g}, CD by {cdr:.2g} "
                                        f"over the last {w} iterations", n, final, clr, cdr)
    how = "residual targets reached" if reached else f"residuals below {residual_tol:g}"
    return SteadyConvergence(True, f"{how} in {n} iterations, CL/CD settled to {max(clr, cdr):.1g}", n, final, clr, cdr)


@dataclass(frozen=True)
class LimitCycle:
    """Statistics of periodic vortex shedding over whole periods.

    Parameters
    ----------
    strouhal : float
        ``f L / Q`` from the zero crossings of CL.
    strouhal_fft : float
        The same from the refined FFT peak of CL (a cross-check).
    cd_mean : float
        Mean drag coefficient over the whole periods.
    cl_amplitude : float
        Mean of the per-period half peak-to-peak CL.
    cl_rms : float
        RMS of CL about its mean.
    periods : int
        Whole periods used.
    t_start, t_end : float
        Time window used [s].
    settled : bool
        Per-period CL amplitude and period vary by less than 1 % over the
        window (a limit cycle), with at least 3 periods.
    amplitude_drift : float
        Relative spread of the per-period CL amplitudes.
    """

    strouhal: float
    strouhal_fft: float
    cd_mean: float
    cl_amplitude: float
    cl_rms: float
    periods: int
    t_start: float
    t_end: float
    settled: bool
    amplitude_drift: float


def limit_cycle(t, cl, cd, length, speed, t_min=None, max_periods=None):
    """Strouhal number, mean drag and lift amplitude over whole shedding periods.

    Upward zero crossings of ``CL - mean(CL)`` (linearly interpolated in time)
    delimit the periods; the window is the last ``max_periods`` whole periods
    after ``t_min``.

    Parameters
    ----------
    t : ndarray, shape (T,)
        Times [s] (increasing; unequal steps allowed).
    cl, cd : ndarray, shape (T,)
        Lift and drag coefficients.
    length : float
        Characteristic length L [m].
    speed : float
        Free-stream speed Q [m/s].
    t_min : float, optional
        Ignore times before this (the transient).
    max_periods : int, optional
        Use at most this many of the last periods.

    Returns
    -------
    LimitCycle
        The statistics.

    Raises
    ------
    ModelFileError
        Fewer than two whole periods in the window.
    """
    t, cl, cd = (np.asarray(a, dtype=float) for a in (t, cl, cd))
    sel = np.ones(len(t), bool) if t_min is None else t >= t_min
    t, cl, cd = t[sel], cl[sel], cd[sel]
    c = cl - cl.mean() if len(cl) else cl
    up = np.nonzero((c[:-1] < 0) & (c[1:] >= 0))[0]
    tc = t[up] - c[up] * (t[up + 1] - t[up]) / (c[up + 1] - c[up])
    if max_periods is not None and len(tc) > max_periods + 1:
        tc = tc[-(max_periods + 1):]
    if len(tc) < 3:
        raise ModelFileError(f"only {max(len(tc) - 1, 0)} whole shedding periods after t = {t[0] if len(t) else np.nan:g} s; run longer")
    t0, t1 = tc[0], tc[-1]
    periods = len(tc) - 1
    # uniform resampling for means and the FFT
    tu = np.linspace(t0, t1, max(64 * periods, 512), endpoint=False)
    clu, cdu = np.interp(tu, t, cl), np.interp(tu, t, cd)
    f = periods / (t1 - t0)
    amps = np.array([0.5 * np.ptp(cl[(t >= a) & (t <= b)]) for a, b in zip(tc[:-1], tc[1:])])
    per = np.diff(tc)
    drift = float(np.ptp(amps) / np.mean(amps)) if len(amps) else np.nan
    settled = periods >= 3 and drift < 0.01 and np.ptp(per) / np.mean(per) < 0.01
    x = (clu - clu.mean()) * np.hanning(len(clu))
    spec = np.abs(np.fft.rfft(x))
    freqs = np.fft.rfftfreq(len(x), tu[1] - tu[0])
    k = int(np.argmax(spec[1:]) + 1)
    if 1 <= k < len(spec) - 1:
        a, b, g = np.log(spec[k - 1:k + 2] + 1e-300)
        k = k + 0.5 * (a - g) / (a - 2 * b + g)
    f_fft = float(np.interp(k, np.arange(len(freqs)), freqs))
    return LimitCycle(strouhal=f * length / speed, strouhal_fft=f_fft * length / speed, cd_mean=float(cdu.mean()),
                      cl_amplitude=float(amps.mean()), cl_rms=float(np.std(clu)), periods=periods,
                      t_start=float(t0), t_end=float(t1), settled=bool(settled), amplitude_drift=drift)
