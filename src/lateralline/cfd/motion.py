"""Moving-mesh URANS of a pitching body: ``pimpleFoam`` on a rigidly rotating O-grid.

The whole mesh turns as a solid body (``dynamicMotionSolverFvMesh``,
``solidBody``, ``oscillatingRotatingMotion``) about the pivot, so the free
stream stays fixed in the laboratory frame while the body's angle of attack is
``alpha(t) = offset + amplitude sin(2 pi f t)``. The body wall is a
``movingWallVelocity`` (no slip relative to the moving wall); the far field
keeps the free-stream conditions of the steady cases. Every dictionary is
written explicitly (no coded dictionaries: they are refused when running as
root).

Frames: the case's mesh is the body frame at ``t = 0``. OpenFOAM's velocity
is the absolute (laboratory) velocity; :func:`~lateralline.cfd.urans.read_urans`
returns it in body-frame components. The mesh turns by ``-(alpha - offset)``
(counter-clockwise positive), so that a free stream ``Q (cos offset, sin offset)``
meets the body at ``alpha(t)``. Forces are in the wind axes of the mean flow
(lift normal to the free stream), the moment about the pivot, nose-up
positive, on ``0.5 Q^2 L span``.
"""

from __future__ import annotations

import re
import shutil
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from lateralline.errors import ConfigError, ModelFileError

from ..flow import SinusoidalRotation
from ..flow.recorded import harmonic_fit  # noqa: F401  (re-exported: the fits of the URANS records)
from .case import SteadyRANS, write_case, write_control_dict
from .foamdict import write_foam_dict
from .mesh import read_mesh_meta

__all__ = ["PitchMotion", "URANS", "write_urans_case", "write_motion_dict", "copy_initial_fields", "motion_from_table", "harmonic_fit"]


@dataclass(frozen=True)
class PitchMotion:
    """A sinusoidal pitch about a fixed pivot.

    Parameters
    ----------
    amplitude_deg : float
        Pitch amplitude [deg] (angle of attack ``offset + amplitude sin(2 pi f t)``).
    frequency_hz : float
        Pitch frequency f [Hz].
    offset_deg : float
        Mean angle of attack [deg].
    pivot : tuple of float
        Pivot (x, y) [m] in the body frame.
    """

    amplitude_deg: float
    frequency_hz: float
    offset_deg: float = 0.0
    pivot: tuple = (0.0, 0.0)

    def __post_init__(self):
        if not (np.isfinite(self.amplitude_deg) and 0 <= abs(self.amplitude_deg) <= 45):
            raise ConfigError(f"motion amplitude_deg = {self.amplitude_deg!r} must be within [-45, 45] deg")
        if not (np.isfinite(self.frequency_hz) and self.frequency_hz > 0):
            raise ConfigError(f"motion frequency_hz = {self.frequency_hz!r} must be positive and finite")
        if not (np.isfinite(self.offset_deg) and abs(self.offset_deg) <= 45):
            raise ConfigError(f"motion offset_deg = {self.offset_deg!r} must be within [-45, 45] deg")
        if len(self.pivot) != 2 or not np.all(np.isfinite(self.pivot)):
            raise ConfigError(f"motion pivot = {self.pivot!r} must be two finite numbers (x, y) [m]")

    @property
    def period(self):
        """Period 1 / f [s]."""
        return 1.0 / self.frequency_hz

    @property
    def omega(self):
        """Angular frequency 2 pi f [rad/s]."""
        return 2.0 * np.pi * self.frequency_hz

    def alpha_deg(self, t):
        """Angle of attack at times t.

        Parameters
        ----------
        t : array_like, shape (T,)
            Times [s].

        Returns
        -------
        ndarray, shape (T,)
            alpha [deg].
        """
        rotation = SinusoidalRotation(np.radians(self.amplitude_deg), self.frequency_hz, np.radians(self.offset_deg))
        return np.degrees(rotation.alpha(t))

    def rate_deg_s(self, t):
        """Pitch rate d(alpha)/dt at times t.

        Parameters
        ----------
        t : array_like, shape (T,)
            Times [s].

        Returns
        -------
        ndarray, shape (T,)
            d alpha / dt [deg/s].
        """
        return self.amplitude_deg * self.omega * np.cos(self.omega * np.asarray(t, dtype=float))

    def reduced_frequency(self, speed, chord):
        """Reduced frequency ``k = pi f c / Q`` (on the half chord).

        Parameters
        ----------
        speed : float
            Free-stream speed Q [m/s].
        chord : float
            Chord c [m].

        Returns
        -------
        float
            k.
        """
        return np.pi * self.frequency_hz * chord / speed


def motion_from_table(table, pivot=(0.0, 0.0)):
    """A pitch motion from a ``[cfd.motion]`` or scenario ``[motion]`` table.

    Parameters
    ----------
    table : mapping or object
        ``amplitude_deg``, ``frequency_hz``, optional ``offset_deg`` and
        ``pivot_x_m``, ``pivot_y_m`` (keys or attributes).
    pivot : tuple of float
        Pivot (x, y) [m] when the table names none.

    Returns
    -------
    PitchMotion
        The motion.
    """
    get = (lambda k, d=None: table.get(k, d)) if hasattr(table, "get") else (lambda k, d=None: getattr(table, k, d))
    for k in ("amplitude_deg", "frequency_hz"):
        if get(k) is None:
            raise ConfigError(f"motion table has no {k!r}")
    px, py = get("pivot_x_m", pivot[0]), get("pivot_y_m", pivot[1])
    return PitchMotion(float(get("amplitude_deg")), float(get("frequency_hz")), float(get("offset_deg", 0.0) or 0.0),
                       (float(px), float(py)))


@dataclass(frozen=True)
class URANS:
    """Unsteady RANS on the moving mesh: ``pimpleFoam``, backward Euler, a fixed time step.

    Parameters
    ----------
    turbulence : {"kOmegaSST", "kOmegaSSTLM"}
        Turbulence model (the same SST set-up as :class:`~lateralline.cfd.case.SteadyRANS`).
    steps_per_period : int
        Time steps per motion period (``delta_t = T / steps_per_period``).
    samples_per_period : int
        Field writes per period (wall pressure and fields sampled at each).
    periods : float
        Periods to run (start-up included).
    n_outer : int
        PIMPLE outer correctors per step.
    n_correctors : int
        Pressure correctors per outer corrector.
    write_binary : bool
        Binary field files.
    """

    turbulence: str = "kOmegaSST"
    steps_per_period: int = 2000
    samples_per_period: int = 100
    periods: float = 4.0
    n_outer: int = 1
    n_correctors: int = 2
    write_binary: bool = True
    application = "pimpleFoam"

    def __post_init__(self):
        if self.turbulence not in ("kOmegaSST", "kOmegaSSTLM"):
            raise ConfigError(f"turbulence = {self.turbulence!r}: choose 'kOmegaSST' or 'kOmegaSSTLM'")
        if self.samples_per_period < 1 or self.steps_per_period % self.samples_per_period:
            raise ConfigError(f"steps_per_period = {self.steps_per_period!r} must be a multiple of "
                              f"samples_per_period = {self.samples_per_period!r}")
        if not (self.periods > 0):
            raise ConfigError(f"periods = {self.periods!r} must be positive")

    def as_dict(self):
        """The settings as a JSON-friendly dict.

        Returns
        -------
        dict
            Field name to value.
        """
        return asdict(self)


class _Control:
    """What :func:`~lateralline.cfd.case.write_control_dict` needs of a transient solver."""

    application = "pimpleFoam"

    def __init__(self, solver, motion):
        self.end_time = solver.periods * motion.period
        self.delta_t = motion.period / solver.steps_per_period
        self.write_interval = motion.period / solver.samples_per_period
        self.max_courant = 1e3
        self.write_binary = solver.write_binary


def _schemes():
    div = {"default": "none", "div(phi,U)": "Gauss LUST grad(U)", "div((nuEff*dev2(T(grad(U)))))": "Gauss linear"}
    div.update({f"div(phi,{f})": "Gauss limitedLinear 1" for f in ("k", "omega", "ReThetat", "gammaInt")})
    return {
        "ddtSchemes": {"default": "backward"},
        "gradSchemes": {"default": "Gauss linear", "grad(U)": "cellLimited Gauss linear 1",
                        "grad(k)": "cellLimited Gauss linear 1", "grad(omega)": "cellLimited Gauss linear 1"},
        "divSchemes": div,
        "laplacianSchemes": {"default": "Gauss linear limited corrected 0.5"},
        "interpolationSchemes": {"default": "linear"},
        "snGradSchemes": {"default": "limited corrected 0.5"},
        "wallDist": {"method": "meshWave"},
    }


def _solution(solver, non_orthogonal):
    eq = '"(U|k|omega|ReThetat|gammaInt)'
    return {
        "solvers": {
            '"(p|pFinal)"': {"solver": "GAMG", "smoother": "DIC", "tolerance": 1e-7, "relTol": 0.01},
            eq + '"': {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": 1e-9, "relTol": 0.0},
            eq + 'Final"': {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": 1e-9, "relTol": 0.0},
        },
        "PIMPLE": {"momentumPredictor": "yes", "nOuterCorrectors": solver.n_outer, "nCorrectors": solver.n_correctors,
                   "nNonOrthogonalCorrectors": 1 if non_orthogonal > 30 else 0, "correctPhi": "no",
                   "moveMeshOuterCorrectors": "no", "pRefCell": 0, "pRefValue": 0},
        "relaxationFactors": {"equations": {'".*"': 1}},
    }


def _non_orthogonality(case):
    log = case / "log.checkMesh"
    m = re.search(r"non-orthogonality Max:\s*([-+\deE.]+)", log.read_text()) if log.is_file() else None
    return float(m.group(1)) if m else 45.0


def write_motion_dict(case_dir, motion):
    """Write ``constant/dynamicMeshDict``: the whole mesh turning as a solid body about the pivot.

    Parameters
    ----------
    case_dir : str or Path
        The case.
    motion : PitchMotion
        The pitch (the mesh turns by ``-(alpha - offset)`` about the pivot).
    """
    px, py = (float(c) for c in motion.pivot)
    write_foam_dict(Path(case_dir) / "constant" / "dynamicMeshDict", "dynamicMeshDict", {
        "dynamicFvMesh": "dynamicMotionSolverFvMesh", "motionSolverLibs": '("libfvMotionSolvers.so")',
        "motionSolver": "solidBody", "solidBodyMotionFunction": "oscillatingRotatingMotion",
        "oscillatingRotatingMotionCoeffs": {"origin": f"({px!r} {py!r} 0)",
                                            "amplitude": f"(0 0 {-float(motion.amplitude_deg)!r})",
                                            "omega": float(motion.omega)},
    }, location="constant")


_NOSLIP = re.compile(rb"(\n\s*body\s*\{)[^{}]*?(\})")


def _moving_wall(path):
    """Turn the ``body`` condition of a ``U`` file (ascii or binary) into ``movingWallVelocity``."""
    raw = path.read_bytes()
    new, n = _NOSLIP.subn(rb"\1\n        type            movingWallVelocity;\n        value           uniform (0 0 0);\n    \2", raw,
                          count=1)
    if n != 1:
        raise ModelFileError(f"{path}: no 'body' boundary condition found to make a moving wall")
    path.write_bytes(new)


def copy_initial_fields(steady_case, case_dir, fields=("U", "p", "k", "omega", "nut", "ReThetat", "gammaInt")):
    """Start a URANS case from the latest time of a steady run on the same mesh.

    Parameters
    ----------
    steady_case : str or Path
        A finished steady case (same mesh, same turbulence fields).
    case_dir : str or Path
        The URANS case written by :func:`write_urans_case`; its ``0/`` fields
        are replaced (the body's velocity condition stays a moving wall).
    fields : sequence of str
        Field names copied where both cases have them.
    """
    from .read import time_directories

    src, dst = Path(steady_case), Path(case_dir)
    times = time_directories(src)
    if not times:
        raise ModelFileError(f"{src}: no steady result to start from")
    tdir = times[-1][1]
    for name in fields:
        if (tdir / name).is_file() and (dst / "0" / name).is_file():
            shutil.copy2(tdir / name, dst / "0" / name)
    _moving_wall(dst / "0" / "U")


def write_urans_case(case_dir, flow, motion, solver, restart=False):
    """Write every dictionary of a moving-mesh URANS case whose mesh exists.

    Parameters
    ----------
    case_dir : str or Path
        Meshed case (gmsh O-grid of :func:`~lateralline.cfd.mesh.gmsh_mesh`).
    flow : Flow
        Free stream (``alpha_deg`` is ignored: the motion's offset is the mean angle).
    motion : PitchMotion
        The pitch.
    solver : URANS
        Turbulence model and time stepping.
    restart : bool
        Only rewrite ``controlDict`` to continue from the latest time.
    """
    from dataclasses import replace

    case = Path(case_dir)
    if not read_mesh_meta(case):
        raise ModelFileError(f"{case}: no mesh (constant/lateralline_mesh.json missing); make the mesh first")
    flow = replace(flow, alpha_deg=float(motion.offset_deg))
    ctl = _Control(solver, motion)
    if not restart:
        write_case(case, flow, SteadyRANS(turbulence=solver.turbulence), cof_r=motion.pivot)
        write_foam_dict(case / "system" / "fvSchemes", "fvSchemes", _schemes(), location="system")
        write_foam_dict(case / "system" / "fvSolution", "fvSolution", _solution(solver, _non_orthogonality(case)),
                        location="system")
        write_motion_dict(case, motion)
        _moving_wall(case / "0" / "U")
    write_control_dict(case, flow, ctl, cof_r=motion.pivot, start="latestTime" if restart else "startTime")
    cd = case / "system" / "controlDict"
    text = cd.read_text()
    cd.write_text(re.sub(r"adjustTimeStep\s+yes;", "adjustTimeStep  no;", text))

