"""The POD study of the thesis' Table 3.1 and Fig. 3.1: Ē and energy against the number of modes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bodies import Body
from ..estimation import OfflineModel
from ..flow import SnapshotSet
from ..offline import build_reduced_model, resolve_scenario
from ..pod import POD, percent_error
from ..scenario import Scenario
from ..sensors import SensorLayout
from .thesis import TABLE_3_1

__all__ = ["PodStudy", "run_pod_study"]


@dataclass(frozen=True, eq=False)
class PodStudy:
    """Mode-selection results of one formulation (Table 3.1, Fig. 3.1).

    Parameters
    ----------
    formulation : str
    n_modes : numpy.ndarray of int, shape (R,)
    ebar_mean, ebar_max : numpy.ndarray, shape (R,)
        Ē over the library snapshots [%].
    energy_fraction : numpy.ndarray, shape (R,)
        Energy fraction of each mode.
    snapshots : SnapshotSet
        The library.
    pod : POD
        The fitted model.
    body : Body
        The robot body.
    layout : SensorLayout
        Its sensors.
    scenario : Scenario
        The settings of the study.
    """

    formulation: str
    n_modes: np.ndarray
    ebar_mean: np.ndarray
    ebar_max: np.ndarray
    energy_fraction: np.ndarray
    snapshots: SnapshotSet
    pod: POD
    body: Body
    layout: SensorLayout
    scenario: Scenario

    def speed_error(self, snapshot_index, n_modes):
        """Reconstruction error of one library snapshot with ``n_modes`` modes (Fig. 3.1).

        Parameters
        ----------
        snapshot_index : int
            Which library snapshot.
        n_modes : int
            Leading modes used.

        Returns
        -------
        error : numpy.ndarray, shape (P,)
            ``|reconstructed - true|`` local speed at the fluid points [m/s].
        ebar : float
            Its Ē (eq. 3.1) [%].
        """
        snaps, pod = self.snapshots, self.pod
        true = snaps.speed_field[snapshot_index]
        vec = pod.field_vectors(snaps.u[snapshot_index], snaps.v[snapshot_index])
        recon = pod.reconstruct_speed(pod.transform(vec, n_modes))
        return np.abs(recon - true), float(percent_error(true, recon))

    def summary(self, other=None):
        """The study as a JSON-ready dict (what ``lateralline pod --json`` prints).

        Parameters
        ----------
        other : PodStudy, optional
            The same library under the other formulation, reported beside.

        Returns
        -------
        dict
            ``n_modes``, ``ebar_percent``, ``ebar_max_percent``,
            ``energy_fraction``, the library and grid sizes, the thesis'
            Table 3.1 and, with ``other``, ``other_formulation``.
        """
        f = self.scenario.field
        out = {
            "scenario": self.scenario.name, "formulation": self.formulation, "n_modes": self.n_modes.tolist(),
            "ebar_percent": self.ebar_mean.tolist(), "ebar_max_percent": self.ebar_max.tolist(),
            "energy_fraction": self.energy_fraction.tolist(),
        }
        if other is not None:
            out["other_formulation"] = {
                "formulation": other.formulation, "ebar_percent": other.ebar_mean.tolist(),
                "energy_fraction": other.energy_fraction.tolist(),
            }
        out.update({
            "n_snapshots": int(self.snapshots.n_snapshots), "n_fluid_points": int(self.snapshots.n_points),
            "field_grid_m": [f.x_min_m, f.x_max_m, f.y_min_m, f.y_max_m, f.nx, f.ny],
            "thesis_table_3_1_percent": list(TABLE_3_1.values()),
        })
        return out


def run_pod_study(sc: Scenario, formulation=None, model: OfflineModel | None = None) -> PodStudy:
    """Build the library, fit the POD and tabulate Ē against the mode count.

    Parameters
    ----------
    sc : Scenario
        All settings; ``pod.max_modes_report`` caps the mode counts tabulated.
    formulation : {"components", "speed"}, optional
        Replaces ``sc.pod.formulation`` when given.
    model : OfflineModel, optional
        An offline model of this scenario already built: its library (and
        its POD, if of this formulation) are reused.

    Returns
    -------
    PodStudy
        Mean and maximum Ē [%] over the library and the energy fraction for
        1 to ``min(pod.max_modes_report, modes available)`` modes, with the
        objects used.

    Examples
    --------
    >>> import lateralline as ll
    >>> study = ll.run_pod_study(ll.load_scenario("joukowski", ["field.nx=41"]))
    >>> e1, e2 = study.ebar_mean[:2]   # Ē [%] with 1 and 2 modes: two modes are exact (rounding only)
    >>> print(study.formulation, study.n_modes[:2], f"{e1:.1f} %", e2 < 1e-10)
    components [1 2] 12.8 % True
    """
    sc = resolve_scenario(sc)
    body, layout, snaps, pod = build_reduced_model(sc, formulation, model)
    top = min(sc.pod.max_modes_report, pod.n_available)
    counts = np.arange(1, top + 1)
    errs = [pod.library_error(snaps, k) for k in counts]
    return PodStudy(
        formulation=pod.formulation, n_modes=counts, ebar_mean=np.array([e.mean() for e in errs]),
        ebar_max=np.array([e.max() for e in errs]), energy_fraction=pod.energy_fraction_[:top],
        snapshots=snaps, pod=pod, body=body, layout=layout, scenario=sc,
    )
