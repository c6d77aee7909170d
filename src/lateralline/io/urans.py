"""The shipped viscous unsteady runs (moving-mesh URANS) and the independent steady hold-outs, as plain arrays.

Layout of ``src/lateralline/data/urans_<run>.npz`` (``scripts/cfd_urans.py``):
``wall_t`` (W,) [s], ``wall_x``, ``wall_y`` (m,) [m] the wall-face centres
(body frame), ``wall_nodes`` (m, 2) [m] the wall polygon (face ``i`` between
nodes ``i`` and ``i + 1``), ``wall_p`` (W, m) [Pa]; ``force_t`` (S,) [s] with ``cl``,
``cd``, ``cm`` (S,) at every solver step; ``field_t`` (F,) [s], ``x`` (nx,),
``y`` (ny,) [m] and ``u``, ``v`` [m/s], ``p`` [Pa] of shape (F, ny, nx)
(NaN inside the body; stored as ``field_dtype``, float16 in the shipped runs); ``meta`` a JSON string (motion, mesh, time step,
turbulence model, residuals, wall time, OpenFOAM version, frames).

Layout of ``src/lateralline/data/steady_holdouts_joukowski.npz``
(``scripts/cfd_steady_holdouts.py``): per case ``speed`` [m/s],
``alpha_deg`` [deg], ``converged``, ``cl``, ``cd``, ``cm``; ``wall_x``,
``wall_y`` (m,) [m], ``wall_nodes`` (m, 2) [m] and ``wall_p`` (case, m) [Pa]
at every wall face;
``surface_theta`` (S,) [rad], ``surface_x``, ``surface_y`` (S,) [m] and
``surface_p`` (case, S) [Pa] at the shipped library's 360 surface points;
``meta`` (JSON).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError, ModelFileError
from ..flow.truth import SinusoidalRotation
from .arrays import read_npz

__all__ = ["UransRun", "urans_runs", "read_urans_run", "read_steady_holdouts", "DATA"]

DATA = Path(__file__).resolve().parent.parent / "data"
_KEYS = ("wall_t", "wall_x", "wall_y", "wall_p", "force_t", "cl", "cd", "cm", "meta")


@dataclass(frozen=True)
class UransRun:
    """One URANS run of a pitching body.

    Parameters
    ----------
    name : str
        Run name.
    meta : dict
        The run's metadata (``motion``, ``speed_m_s``, ``cells``,
        ``time_step_s``, ``turbulence``, ``wall_time_s``, ...).
    wall_t : ndarray, shape (W,)
        Times of the wall-pressure samples [s].
    wall_x, wall_y : ndarray, shape (m,)
        Wall-face centres [m], body frame.
    wall_nodes : ndarray, shape (m, 2)
        The wall polygon [m] (counter-clockwise), face ``i`` between nodes
        ``i`` and ``i + 1``.
    wall_p : ndarray, shape (W, m)
        Wall pressure [Pa] relative to the far field.
    force_t : ndarray, shape (S,)
        Solver step times [s].
    cl, cd, cm : ndarray, shape (S,)
        Lift, drag (wind axes of the mean flow) and pitching-moment (about
        the pivot, nose-up positive) coefficients.
    field_t : ndarray, shape (F,)
        Times of the field frames [s] (empty if none).
    x, y : ndarray, shape (nx,), (ny,)
        Field grid [m].
    u, v, p : ndarray, shape (F, ny, nx)
        Absolute velocity in body-frame components [m/s] and pressure [Pa];
        NaN inside the body.
    """

    name: str
    meta: dict
    wall_t: np.ndarray
    wall_x: np.ndarray
    wall_y: np.ndarray
    wall_nodes: np.ndarray
    wall_p: np.ndarray
    force_t: np.ndarray
    cl: np.ndarray
    cd: np.ndarray
    cm: np.ndarray
    field_t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    v: np.ndarray
    p: np.ndarray

    def alpha_deg(self, t):
        """The prescribed angle of attack at times t.

        Parameters
        ----------
        t : array_like, shape (T,)
            Times [s].

        Returns
        -------
        ndarray, shape (T,)
            alpha [deg].
        """
        m = self.meta["motion"]
        rotation = SinusoidalRotation(np.radians(m["amplitude_deg"]), m["frequency_hz"], np.radians(m.get("offset_deg", 0.0)))
        return np.degrees(rotation.alpha(t))


def urans_runs():
    """Names of the shipped URANS runs.

    Returns
    -------
    list of str
        ``<run>`` of every ``data/urans_<run>.npz``.
    """
    return sorted(p.stem[len("urans_"):] for p in DATA.glob("urans_*.npz"))


def _meta(where, data):
    try:
        return json.loads(str(np.asarray(data["meta"]).item()))
    except (ValueError, TypeError) as exc:
        raise ModelFileError(f"{where}: variable 'meta' is not a JSON string ({exc})") from None


def read_urans_run(name_or_path):
    """A shipped URANS run by name (see :func:`urans_runs`) or a file written by ``scripts/cfd_urans.py``.

    Parameters
    ----------
    name_or_path : str or pathlib.Path
        Run name (``"thesis_sst"``) or ``.npz`` path.

    Returns
    -------
    UransRun
        The run (float64 arrays).

    Raises
    ------
    ConfigError
        An unknown run name.
    ModelFileError
        A file that is not a URANS run.
    """
    text = str(name_or_path)
    path = Path(text)
    if not path.suffix:
        path = DATA / f"urans_{text}.npz"
        if not path.is_file():
            raise ConfigError(f"no shipped URANS run {text!r}; there are: {', '.join(urans_runs()) or 'none'}")
    data = read_npz(path)
    where = str(path)
    missing = [k for k in _KEYS if k not in data]
    if missing:
        raise ModelFileError(f"{where}: not a URANS run (missing {', '.join(missing)})")
    f = {k: np.asarray(data[k], dtype=float) for k in data if k not in ("meta", "field_dtype")}
    if f["wall_p"].shape != (len(f["wall_t"]), len(f["wall_x"])):
        raise ModelFileError(f"{where}: 'wall_p' has shape {f['wall_p'].shape}, expected ({len(f['wall_t'])}, {len(f['wall_x'])})")
    empty = np.zeros((0, 0, 0))
    return UransRun(name=path.stem.removeprefix("urans_"), meta=_meta(where, data),
                    **{k: f[k] for k in ("wall_t", "wall_x", "wall_y", "wall_p", "force_t", "cl", "cd", "cm")},
                    wall_nodes=f.get("wall_nodes", np.zeros((0, 2))),
                    field_t=f.get("field_t", np.zeros(0)), x=f.get("x", np.zeros(0)), y=f.get("y", np.zeros(0)),
                    u=f.get("u", empty), v=f.get("v", empty), p=f.get("p", empty))


def read_steady_holdouts(path=None):
    """The independent steady RANS hold-out cases (in no shipped library).

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The file (default the shipped ``steady_holdouts_joukowski.npz``).

    Returns
    -------
    dict
        ``speed`` [m/s], ``alpha_deg`` [deg], ``converged``, ``cl``, ``cd``,
        ``cm`` (case,); ``wall_x``, ``wall_y`` (m,) [m], ``wall_p`` (case, m)
        [Pa]; ``surface_theta`` (S,) [rad], ``surface_x``, ``surface_y``
        (S,) [m], ``surface_p`` (case, S) [Pa]; ``meta`` (dict).
    """
    path = DATA / "steady_holdouts_joukowski.npz" if path is None else Path(path)
    data = read_npz(path)
    need = ("speed", "alpha_deg", "surface_theta", "surface_p", "wall_p", "meta")
    missing = [k for k in need if k not in data]
    if missing:
        raise ModelFileError(f"{path}: not a steady hold-out file (missing {', '.join(missing)})")
    out = {k: (np.asarray(v, dtype=bool) if k == "converged" else np.asarray(v, dtype=float)) for k, v in data.items() if k != "meta"}
    out["speed"], out["alpha_deg"] = np.round(out["speed"], 6), np.round(out["alpha_deg"], 6)
    out["meta"] = _meta(str(path), data)
    return out
