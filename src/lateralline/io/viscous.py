"""Viscous snapshot libraries used as the *truth* of a simulation (``truth.file``): the shipped CFD libraries and our netCDF layout.

Two layouts are read into one :class:`~lateralline.flow.SnapshotSet` with a
field grid, surface probes with pressure, and a flow condition per case:

* the CFD library ``.npz`` written by the OpenFOAM sweep (branch ``cfd``;
  ``src/lateralline/data/*_viscous_library.npz``): ``speed`` [m/s],
  ``alpha_deg`` [deg], ``converged`` (bool), ``x`` (nx,), ``y`` (ny,) [m],
  ``u``, ``v`` [m/s], ``p`` [Pa] of shape (case, ny, nx), NaN inside the body,
  ``surface_theta`` (S,) [rad], ``surface_x``, ``surface_y`` (S,) [m],
  ``surface_p`` (case, S) [Pa] and ``meta`` (a JSON string: body, frame,
  fluid, solver);
* anything :func:`~lateralline.io.read_snapshots` reads (our netCDF layout
  ``*.nc``, which ``lateralline cfd`` writes), with flow parameters per
  snapshot.

Cases flagged as not converged are left out (never silently: the dropped
names are kept in ``attrs["dropped_cases"]``), unless asked for.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import ConfigError, ModelFileError
from ..flow.snapshots import SnapshotSet
from .arrays import read_npz
from .checked import snapshot_set
from .readers import read_snapshots

__all__ = ["SHIPPED_LIBRARIES", "library_path", "read_truth_library"]

#: Names of the viscous libraries shipped with the package (``truth.file = "library:<name>"``) and their files.
SHIPPED_LIBRARIES = {
    "joukowski_viscous": "joukowski_viscous_library.npz",
    "naca0012_viscous": "naca0012_viscous_library.npz",
}
_CFD_KEYS = ("speed", "alpha_deg", "x", "y", "u", "v", "surface_theta")


def library_path(name, base=None, setting="truth.file"):
    """The file behind a ``truth.file`` value: ``library:<name>`` for a shipped library, else a path.

    Parameters
    ----------
    name : str or pathlib.Path
        ``library:joukowski_viscous`` (see :data:`SHIPPED_LIBRARIES`) or a
        file path.
    base : pathlib.Path, optional
        Directory a relative path is taken from (the scenario file's).
    setting : str
        The setting named in an error (``truth.file``, ``library.file``).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ConfigError
        If a ``library:`` name is unknown or its file is not installed, or the file does not exist.
    """
    text = str(name)
    if text.startswith("library:"):
        key = text.split(":", 1)[1]
        if key not in SHIPPED_LIBRARIES:
            raise ConfigError(f"{setting} = {text!r}: unknown shipped library; choose from {', '.join(SHIPPED_LIBRARIES)}")
        path = Path(__file__).resolve().parent.parent / "data" / SHIPPED_LIBRARIES[key]
        if not path.is_file():
            raise ConfigError(f"{setting} = {text!r}: the library file {path.name} is not installed with this version")
        return path
    path = Path(text)
    if base is not None and not path.is_absolute():
        path = Path(base) / path
    if not path.exists():
        raise ConfigError(f"{setting} = {text!r}: no such file")
    return path


def _read_cfd_npz(path, data, converged_only):
    where = str(path)
    missing = [k for k in _CFD_KEYS if k not in data]
    if missing:
        raise ModelFileError(f"{where}: not a CFD library (missing {', '.join(missing)}); variables found: {', '.join(sorted(data))}")
    u = np.asarray(data["u"], dtype=float)
    if u.ndim != 3:
        raise ModelFileError(f"{where}: variable 'u' has shape {u.shape}, expected (case, ny, nx)")
    m = u.shape[0]
    ok = np.asarray(data.get("converged", np.ones(m, bool)), dtype=bool)
    if ok.shape != (m,):
        raise ModelFileError(f"{where}: variable 'converged' has shape {ok.shape}, expected ({m},)")
    speed = np.round(np.asarray(data["speed"], dtype=float), 6)  # undo the float32 storage (0.2 is not 0.2000000029)
    alpha_deg = np.round(np.asarray(data["alpha_deg"], dtype=float), 6)
    names = [f"Q{q:.3f}_a{a:+05.1f}" for q, a in zip(speed, alpha_deg)]
    keep = ok if converged_only else np.ones(m, bool)
    if not keep.any():
        raise ModelFileError(f"{where}: no converged case in the library")
    mask = np.all(np.isfinite(u), axis=0) & np.all(np.isfinite(np.asarray(data["v"], dtype=float)), axis=0)
    meta = {}
    if "meta" in data:
        try:
            meta = json.loads(str(np.asarray(data["meta"]).item()))
        except (ValueError, TypeError) as exc:
            raise ModelFileError(f"{where}: variable 'meta' is not a JSON string ({exc})") from None
    arrays = {
        "u": u[keep][:, mask], "v": np.asarray(data["v"], dtype=float)[keep][:, mask],
        "speed": speed[keep], "alpha": np.radians(alpha_deg[keep]), "x": np.asarray(data["x"], float),
        "y": np.asarray(data["y"], float), "mask": mask, "probe_theta": np.asarray(data["surface_theta"], float),
    }
    if "p" in data:
        p = np.asarray(data["p"], dtype=float)
        mask_p = mask & np.all(np.isfinite(p), axis=0)
        if not np.array_equal(mask_p, mask):
            raise ModelFileError(f"{where}: 'p' is NaN at {int((mask & ~mask_p).sum())} fluid points where u and v are finite")
        arrays["p"] = p[keep][:, mask]
    if "surface_p" in data:
        arrays["probe_p"] = np.asarray(data["surface_p"], dtype=float)[keep]
    if "surface_x" in data and "surface_y" in data:
        arrays["probe_z"] = np.asarray(data["surface_x"], float) + 1j * np.asarray(data["surface_y"], float)
    rho = float(meta.get("fluid", {}).get("rho_kg_m3", 1000.0))
    attrs = {"source": f"CFD library {path.name}", "no_slip": True, "density_kg_m3": rho,
             "body": meta.get("body", {}).get("shape", ""), "frame": meta.get("body", {}).get("frame", ""),
             "solver": meta.get("solver", ""), "cases": [n for n, k in zip(names, keep) if k],
             "dropped_cases": [n for n, k in zip(names, keep) if not k], "meta": json.dumps(meta)}
    return snapshot_set(where, **arrays, attrs=attrs)


def read_truth_library(path, converged_only=True) -> SnapshotSet:
    """A viscous library as a :class:`SnapshotSet` with pressure and surface probes, ready to be a truth.

    Parameters
    ----------
    path : str or pathlib.Path
        A CFD library ``.npz`` (module docstring) or any file
        :func:`~lateralline.io.read_snapshots` reads (netCDF: our layout).
    converged_only : bool
        Leave out the cases flagged not converged (their names go to
        ``attrs["dropped_cases"]``).

    Returns
    -------
    SnapshotSet
        On a field grid, with ``speed`` [m/s], ``alpha`` [rad] per case.

    Raises
    ------
    ModelFileError
        If the file is unreadable, has no flow parameters per case, or no field grid.
    """
    path = Path(path)
    if path.suffix.lower() == ".npz":
        data = read_npz(path)
        if "surface_theta" in data:
            return _read_cfd_npz(path, data, converged_only)
    snaps = read_snapshots(path)
    if snaps.speed is None:
        raise ModelFileError(f"{str(path)!r}: no flow parameters (speed, alpha) per snapshot; a truth needs them")
    if not snaps.is_structured:
        raise ModelFileError(f"{str(path)!r}: scattered points; a truth library needs a field grid")
    converged = snaps.attrs.get("converged")
    if converged_only and converged is not None and not np.all(np.asarray(converged, bool)):
        raise ModelFileError(f"{str(path)!r}: cases flagged not converged; leave them out of the file")
    return snaps
