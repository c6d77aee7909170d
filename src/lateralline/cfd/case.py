"""OpenFOAM case set-up: every dictionary written explicitly for a body in a free stream.

The free stream has speed Q and comes in at angle of attack alpha to the
body's x axis (counter-clockwise positive): far-field velocity
``Q (cos alpha, sin alpha)`` in the body frame. Forces are reported in the
wind axes: drag along ``(cos alpha, sin alpha)``, lift along
``(-sin alpha, cos alpha)``, pitching moment nose-up positive (about ``-z``)
around the reference point; ``C = F / (0.5 Q^2 L span)``. OpenFOAM's
incompressible solvers work with the kinematic pressure ``p / rho`` [m^2/s^2];
the readers convert to Pa.

Two set-ups: :class:`SteadyRANS` (``simpleFoam``, k-omega SST) and
:class:`TransientLaminar` (``pimpleFoam``, laminar, adjustable time step,
``patchProbes`` of the surface pressure).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lateralline.errors import ConfigError, ModelFileError

from ..io.files import write_json
from .foamdict import nonuniform_field, write_foam_dict
from .mesh import read_mesh_meta

CASE_META = "lateralline_case.json"

__all__ = ["Flow", "SteadyRANS", "TransientLaminar", "wind_axes", "write_case", "write_control_dict", "vortex_perturbation"]


@dataclass(frozen=True)
class Flow:
    """Free stream and fluid.

    Parameters
    ----------
    speed : float
        Free-stream speed Q [m/s].
    alpha_deg : float
        Angle of attack [deg], counter-clockwise from the body's x axis.
    nu : float
        Kinematic viscosity [m^2/s] (water 1.0e-6).
    rho : float
        Density [kg/m^3] (to convert kinematic pressure to Pa).
    turbulence_intensity : float
        Free-stream turbulence intensity Tu for RANS (``k = 1.5 (Tu Q)^2``).
    viscosity_ratio : float
        Free-stream ``nu_t / nu`` for RANS (sets omega).
    """

    speed: float
    alpha_deg: float = 0.0
    nu: float = 1.0e-6
    rho: float = 1000.0
    turbulence_intensity: float = 0.005
    viscosity_ratio: float = 1.0

    def __post_init__(self):
        for k in ("speed", "nu", "rho", "turbulence_intensity", "viscosity_ratio"):
            v = getattr(self, k)
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(f"flow {k} = {v!r} must be positive and finite")
        if not np.isfinite(self.alpha_deg) or abs(self.alpha_deg) > 180:
            raise ConfigError(f"flow alpha_deg = {self.alpha_deg!r} must be within [-180, 180] deg")

    def reynolds(self, length):
        """Reynolds number ``Q L / nu``.

        Parameters
        ----------
        length : float
            Characteristic length L [m].

        Returns
        -------
        float
            Re.
        """
        return self.speed * length / self.nu

    @property
    def velocity(self):
        """Free-stream velocity ``(u, v)`` [m/s] in the body frame, shape (2,)."""
        a = np.deg2rad(self.alpha_deg)
        return self.speed * np.array([np.cos(a), np.sin(a)])


@dataclass(frozen=True)
class SteadyRANS:
    """Steady RANS, ``simpleFoam`` with k-omega SST (SIMPLEC).

    Parameters
    ----------
    iterations : int
        Maximum iterations.
    residual_p, residual_U, residual_turb : float
        Initial-residual targets at which ``simpleFoam`` stops.
    stop_window : int
        Iterations of the early stop: the run is stopped (fields written)
        once CL and CD have varied by less than ``stop_tol * max(0.1, |C|)``
        over the last ``stop_window`` iterations.
    stop_tol : float
        Tolerance of the early stop (0 disables it).
    min_iterations : int
        No early stop before this many iterations.
    write_binary : bool
        Binary field files.
    turbulence : {"kOmegaSST", "kOmegaSSTLM", "laminar"}
        Turbulence model: fully turbulent k-omega SST; SST with the
        Langtry-Menter gamma-Re_theta transition model; or ``"laminar"`` for a
        steady laminar flow (e.g. a cylinder at Re < 47).
    """

    iterations: int = 3000
    residual_p: float = 1e-5
    residual_U: float = 1e-6
    residual_turb: float = 1e-6
    write_binary: bool = True
    turbulence: str = "kOmegaSST"
    stop_window: int = 300
    stop_tol: float = 1e-3
    min_iterations: int = 500
    application = "simpleFoam"

    def __post_init__(self):
        if self.turbulence not in ("kOmegaSST", "kOmegaSSTLM", "laminar"):
            raise ConfigError(f"turbulence = {self.turbulence!r}: choose 'kOmegaSST', 'kOmegaSSTLM' or 'laminar'")
        if self.iterations < 1:
            raise ConfigError(f"iterations = {self.iterations!r} must be >= 1")


@dataclass(frozen=True)
class TransientLaminar:
    """Unsteady laminar ``pimpleFoam`` (PISO mode), backward Euler in time, adjustable step.

    Parameters
    ----------
    end_time : float
        End of the run [s].
    max_courant : float
        Largest Courant number of the adjustable time step.
    delta_t : float
        First time step [s].
    write_interval : float
        Interval of field output [s] (adjusted run time).
    n_correctors : int
        Pressure correctors per step.
    write_binary : bool
        Binary field files.
    """

    end_time: float = 10.0
    max_courant: float = 0.8
    delta_t: float = 1e-3
    write_interval: float = 1e9
    n_correctors: int = 2
    write_binary: bool = True
    application = "pimpleFoam"


def wind_axes(alpha_deg):
    """Drag and lift directions in the body frame.

    Parameters
    ----------
    alpha_deg : float
        Angle of attack [deg].

    Returns
    -------
    drag : ndarray, shape (3,)
        ``(cos alpha, sin alpha, 0)``.
    lift : ndarray, shape (3,)
        ``(-sin alpha, cos alpha, 0)``.
    """
    a = np.deg2rad(alpha_deg)
    return np.array([np.cos(a), np.sin(a), 0.0]), np.array([-np.sin(a), np.cos(a), 0.0])


def _vec(v):
    return "(" + " ".join(f"{float(x):.12g}" for x in v) + ")"


def write_control_dict(case_dir, flow, solver, probes=None, cof_r=None, start="startTime", end_time=None,
                       write_interval=None):
    """Write ``system/controlDict`` with the force, residual and surface-probe function objects.

    Parameters
    ----------
    case_dir : str or Path
        The case (with the mesh and its ``lateralline_mesh.json``).
    flow : Flow
        Free stream (sets the force directions and reference speed).
    solver : SteadyRANS or TransientLaminar
        The set-up.
    probes : ndarray, shape (M, 2), optional
        Surface points [m] (body frame) for ``patchProbes`` of p every step.
    cof_r : sequence of float, optional
        Moment reference point (x, y) [m]; default a quarter of L behind the
        outline's leading (smallest-x) point, on the centroid's y.
    start : {"startTime", "latestTime"}
        Where the solver starts (``latestTime`` to continue a run).
    end_time : float, optional
        Override of the solver's end time / iterations.
    write_interval : float, optional
        Override of the write interval.
    """
    case = Path(case_dir)
    meta = read_mesh_meta(case)
    if not meta:
        raise ModelFileError(f"{case}: no mesh (constant/lateralline_mesh.json missing); make the mesh first")
    L, span = meta["length"], meta["thickness"]
    wall = np.asarray(meta["wall"])
    if cof_r is None:
        cof_r = (float(wall[:, 0].min()) + 0.25 * L, float(meta["centre"][1]))
    drag, lift = wind_axes(flow.alpha_deg)
    steady = isinstance(solver, SteadyRANS)
    end = (solver.iterations if steady else solver.end_time) if end_time is None else end_time
    wint = (end if steady else solver.write_interval) if write_interval is None else write_interval
    wint = min(wint, end)  # the last time is always written (adjustable run time hits multiples of it)
    functions = {
        "forceCoeffs": {
            "type": "forceCoeffs", "libs": '("libforces.so")', "writeControl": "timeStep", "writeInterval": 1,
            "log": "false", "patches": "(body)", "rho": "rhoInf", "rhoInf": 1.0,
            "liftDir": _vec(lift), "dragDir": _vec(drag), "CofR": _vec((cof_r[0], cof_r[1], 0.0)), "pitchAxis": "(0 0 -1)",
            "magUInf": float(flow.speed), "lRef": float(L), "Aref": float(L * span),
        },
        "residuals": {"type": "solverInfo", "libs": '("libutilityFunctionObjects.so")', "fields": '(".*")'},
    }
    if probes is not None:
        pts = np.asarray(probes, dtype=float).reshape(-1, 2)
        functions["surfaceProbes"] = {
            "type": "patchProbes", "libs": '("libsampling.so")', "writeControl": "timeStep", "writeInterval": 1,
            "patch": "body", "fields": "(p)", "probeLocations": [_vec((x, y, 0.0)) for x, y in pts],
        }
    entries = {
        "application": solver.application, "startFrom": start, "startTime": 0, "stopAt": "endTime",
        "endTime": end, "deltaT": 1 if steady else solver.delta_t,
        "writeControl": "timeStep" if steady else "adjustableRunTime", "writeInterval": wint,
        "purgeWrite": 1 if steady else 0, "writeFormat": "binary" if solver.write_binary else "ascii",
        "writePrecision": 10, "writeCompression": "off", "timeFormat": "general", "timePrecision": 10,
        "runTimeModifiable": "true" if steady else "false",
    }
    if not steady:
        entries.update({"adjustTimeStep": "yes", "maxCo": solver.max_courant, "maxDeltaT": 1e9})
    entries["functions"] = functions
    write_foam_dict(case / "system" / "controlDict", "controlDict", entries, location="system")


def _schemes(steady):
    div = {"default": "none", "div(phi,U)": "bounded Gauss linearUpwind grad(U)" if steady else "Gauss LUST grad(U)",
           "div((nuEff*dev2(T(grad(U)))))": "Gauss linear"}
    if steady:
        div.update({f"div(phi,{f})": "bounded Gauss limitedLinear 1" for f in ("k", "omega", "ReThetat", "gammaInt")})
    return {
        "ddtSchemes": {"default": "steadyState" if steady else "backward"},
        "gradSchemes": {"default": "Gauss linear", "grad(U)": "cellLimited Gauss linear 1",
                        "grad(k)": "cellLimited Gauss linear 1", "grad(omega)": "cellLimited Gauss linear 1"},
        "divSchemes": div,
        "laplacianSchemes": {"default": "Gauss linear limited corrected 0.5"},
        "interpolationSchemes": {"default": "linear"},
        "snGradSchemes": {"default": "limited corrected 0.5"},
        "wallDist": {"method": "meshWave"},
    }


def _solution(solver, non_orthogonal):
    sol = {
        "p": {"solver": "GAMG", "smoother": "DIC", "tolerance": 1e-8, "relTol": 0.05},
        "pFinal": {"solver": "GAMG", "smoother": "DIC", "tolerance": 1e-8, "relTol": 0.0},
        '"(U|k|omega|ReThetat|gammaInt)"': {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": 1e-10, "relTol": 0.1},
        '"(U|k|omega|ReThetat|gammaInt)Final"': {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": 1e-10, "relTol": 0.0},
    }
    nno = 1 if non_orthogonal > 30 else 0
    if isinstance(solver, SteadyRANS):
        algo = {"SIMPLE": {"nNonOrthogonalCorrectors": nno, "consistent": "yes",
                           "residualControl": {"p": solver.residual_p, "U": solver.residual_U,
                                               '"(k|omega|ReThetat|gammaInt)"': solver.residual_turb}},
                "relaxationFactors": {"equations": {"U": 0.9, '"(k|omega|ReThetat|gammaInt)"': 0.7}}}
    else:
        algo = {"PIMPLE": {"momentumPredictor": "yes", "nOuterCorrectors": 1, "nCorrectors": solver.n_correctors,
                           "nNonOrthogonalCorrectors": nno, "pRefCell": 0, "pRefValue": 0}}
    return {"solvers": sol, **algo}


def _field(case, name, cls, dims, internal, body, far, channel=None):
    bf = {"body": body, "frontAndBack": {"type": "empty"}}
    if channel is None:
        bf["farfield"] = far
    else:
        bf.update(channel)
    write_foam_dict(case / "0" / name, name, {"dimensions": dims, "internalField": internal, "boundaryField": bf},
                    cls=cls, location="0")


def write_case(case_dir, flow, solver, probes=None, cof_r=None, initial_velocity=None, non_orthogonality=None):
    """Write every dictionary and initial field of a case whose mesh already exists.

    Parameters
    ----------
    case_dir : str or Path
        The case, meshed by :func:`~lateralline.cfd.mesh.gmsh_mesh` or
        :func:`~lateralline.cfd.ogrid.circle_ogrid_mesh`.
    flow : Flow
        Free stream and fluid.
    solver : SteadyRANS or TransientLaminar
        The set-up.
    probes : ndarray, shape (M, 2), optional
        Surface points [m] for ``patchProbes`` of p.
    cof_r : sequence of float, optional
        Moment reference point (x, y) [m] (see :func:`write_control_dict`).
    initial_velocity : ndarray, shape (n_cells, 2), optional
        Initial velocity (u, v) [m/s] at the cell centres (e.g. a free stream
        with an asymmetric perturbation to start vortex shedding early);
        default the uniform free stream.
    non_orthogonality : float, optional
        Largest mesh non-orthogonality [deg]; above 30 a non-orthogonal
        corrector is used. Default from ``checkMesh``'s log in the case.
    """
    case = Path(case_dir)
    if not (case / "constant" / "polyMesh" / "boundary").is_file():
        raise ModelFileError(f"{case}: no mesh (constant/polyMesh/boundary missing); make the mesh first")
    steady = isinstance(solver, SteadyRANS)
    rans = steady and solver.turbulence != "laminar"
    import shutil

    from .read import time_directories

    for _, d in time_directories(case):  # a fresh case: results of an earlier run would be mixed in
        shutil.rmtree(d)
    shutil.rmtree(case / "postProcessing", ignore_errors=True)
    if non_orthogonality is None:
        import re

        log = case / "log.checkMesh"
        m = re.search(r"non-orthogonality Max:\s*([-+\deE.]+)", log.read_text()) if log.is_file() else None
        non_orthogonality = float(m.group(1)) if m else 45.0
    write_control_dict(case, flow, solver, probes=probes, cof_r=cof_r)
    write_json(case / "constant" / CASE_META, {"speed": flow.speed, "alpha_deg": flow.alpha_deg, "nu": flow.nu,
                                                       "rho": flow.rho, "turbulence_intensity": flow.turbulence_intensity,
                                                       "viscosity_ratio": flow.viscosity_ratio,
                                                       "application": solver.application})
    write_foam_dict(case / "system" / "fvSchemes", "fvSchemes", _schemes(steady), location="system")
    write_foam_dict(case / "system" / "fvSolution", "fvSolution", _solution(solver, non_orthogonality), location="system")
    write_foam_dict(case / "constant" / "transportProperties", "transportProperties",
                    {"transportModel": "Newtonian", "nu": f"[0 2 -1 0 0 0 0] {flow.nu!r}"}, location="constant")
    turb = {"simulationType": "RAS", "RAS": {"RASModel": solver.turbulence, "turbulence": "on", "printCoeffs": "on"}} if rans \
        else {"simulationType": "laminar"}
    write_foam_dict(case / "constant" / "turbulenceProperties", "turbulenceProperties", turb, location="constant")
    u, v = (float(c) for c in flow.velocity)
    uinf = f"uniform ({u!r} {v!r} 0)"
    if initial_velocity is None:
        uint = uinf
    else:
        iv = np.asarray(initial_velocity, dtype=float)
        uint = nonuniform_field(np.column_stack([iv[:, 0], iv[:, 1], np.zeros(len(iv))]))
    (case / "0").mkdir(exist_ok=True)
    channel = read_mesh_meta(case).get("channel")
    if channel is not None and flow.alpha_deg != 0:
        raise ConfigError(f"alpha = {flow.alpha_deg!r} deg in a channel with slip side walls: rotate the outline instead")
    zg = {"type": "zeroGradient"}
    ch = (lambda inlet, outlet, sides: {"inlet": inlet, "outlet": outlet, "sides": sides}) if channel is not None \
        else (lambda *a: None)
    _field(case, "U", "volVectorField", "[0 1 -1 0 0 0 0]", uint, {"type": "noSlip"},
           {"type": "freestreamVelocity", "freestreamValue": uinf, "value": uinf},
           ch({"type": "fixedValue", "value": uinf},
              {"type": "inletOutlet", "inletValue": "uniform (0 0 0)", "value": uinf}, {"type": "slip"}))
    _field(case, "p", "volScalarField", "[0 2 -2 0 0 0 0]", "uniform 0", zg,
           {"type": "freestreamPressure", "freestreamValue": "uniform 0", "value": "uniform 0"},
           ch(zg, {"type": "fixedValue", "value": "uniform 0"}, {"type": "slip"}))
    if rans:
        k = 1.5 * (flow.turbulence_intensity * flow.speed) ** 2
        omega = k / (flow.nu * flow.viscosity_ratio)
        nut = k / omega
        io = lambda val: {"type": "inletOutlet", "inletValue": f"uniform {val!r}", "value": f"uniform {val!r}"}  # noqa: E731
        fv = lambda val: {"type": "fixedValue", "value": f"uniform {val!r}"}  # noqa: E731
        _field(case, "k", "volScalarField", "[0 2 -2 0 0 0 0]", f"uniform {k!r}",
               {"type": "fixedValue", "value": "uniform 1e-14"}, io(k), ch(fv(k), io(k), {"type": "slip"}))
        _field(case, "omega", "volScalarField", "[0 0 -1 0 0 0 0]", f"uniform {omega!r}",
               {"type": "omegaWallFunction", "blended": "true", "value": f"uniform {omega!r}"}, io(omega),
               ch(fv(omega), io(omega), {"type": "slip"}))
        calc = {"type": "calculated", "value": f"uniform {nut!r}"}
        _field(case, "nut", "volScalarField", "[0 2 -1 0 0 0 0]", f"uniform {nut!r}",
               {"type": "nutLowReWallFunction", "value": "uniform 0"}, calc, ch(calc, calc, {"type": "slip"}))
        if solver.turbulence == "kOmegaSSTLM":
            tu = 100.0 * flow.turbulence_intensity  # Langtry-Menter free-stream transition-onset Re_theta, Tu [%]
            ret = 1173.51 - 589.428 * tu + 0.2196 / tu**2 if tu <= 1.3 else 331.5 * (tu - 0.5658) ** -0.671
            for name, val in (("ReThetat", ret), ("gammaInt", 1.0)):
                _field(case, name, "volScalarField", "[0 0 0 0 0 0 0]", f"uniform {val!r}", zg, io(val),
                       ch(fv(val), io(val), {"type": "slip"}))
    else:
        for stale in ("k", "omega", "nut", "ReThetat", "gammaInt"):
            (case / "0" / stale).unlink(missing_ok=True)


def vortex_perturbation(x, y, flow, centre=(1.0, 0.5), circulation=1.0, core=0.25):
    """Free stream plus a Lamb-Oseen vortex: an asymmetric start that triggers shedding early.

    Parameters
    ----------
    x, y : ndarray, shape (n,)
        Cell centres [m].
    flow : Flow
        Free stream.
    centre : tuple of float
        Vortex centre [m].
    circulation : float
        Circulation [m^2/s] (counter-clockwise positive).
    core : float
        Core radius [m].

    Returns
    -------
    ndarray, shape (n, 2)
        Velocity (u, v) [m/s].
    """
    dx, dy = np.asarray(x) - centre[0], np.asarray(y) - centre[1]
    r2 = np.maximum(dx * dx + dy * dy, 1e-30)
    ut = circulation / (2 * np.pi * r2) * (1.0 - np.exp(-r2 / core**2))
    u0, v0 = flow.velocity
    return np.column_stack([u0 - ut * dy, v0 + ut * dx])
