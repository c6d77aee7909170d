"""The offline model: one robot's reduced-order model, sensors, filter settings and mapping, in one frozen type.

It sits below both its users: the live stage (:class:`~lateralline.estimation.live.Estimator`)
reads it, the file layer (:mod:`lateralline.io.model_file`) stores it, and
:mod:`lateralline.offline` builds it from a scenario.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bodies import Body
from ..flow.snapshots import SnapshotSet
from ..pod import POD
from ..scenario import Scenario
from ..sensors import NoiseModel, PressureDifferences, SensorLayout
from .grid import GridBayesFilter
from .health import residuals_of
from .parameters import ParameterPosterior
from .transition import RandomWalk

__all__ = ["OfflineModel"]


@dataclass(frozen=True, eq=False)
class OfflineModel:
    """The offline stage of one robot: everything estimation needs, built once (and what a model file holds).

    Built by :func:`lateralline.offline.build_model` (which also keeps the
    body, the snapshot library and the POD, for the studies) or read from a
    model file by :func:`lateralline.io.load_model` (without them: the
    arrays below suffice for live estimation).

    Parameters
    ----------
    scenario : Scenario
        The resolved scenario it was built from.
    layout : SensorLayout
        The N sensors (polar angles [rad], positions [m]).
    measurement : PressureDifferences
        Pairwise pressure differences as quadratic forms of the O coefficients,
        with the noise the likelihood assumes.
    noise : NoiseModel
        Standard deviation per sensor [Pa], shape (N,) (the measurement's;
        the studies also add it to the simulated readings).
    filter_lower, filter_upper : numpy.ndarray, shape (O,)
        Bounds of the filter grid (coefficient units).
    filter_points : numpy.ndarray of int, shape (O,)
        Grid nodes per coefficient.
    filter_diffusion : numpy.ndarray, shape (O,)
        Random-walk standard deviation per sqrt(s) of each coefficient.
    mapping : MLPMapping or InterpolationMapping
        Coefficients -> (alpha [rad], Q [m/s]).
    alpha_edges : numpy.ndarray, shape (B + 1,)
        Bins of the posterior density of alpha [rad].
    speed_edges : numpy.ndarray, shape (S + 1,)
        Bins of the posterior density of the speed [m/s].
    credibility : float
        Probability inside the credible intervals.
    field_x, field_y : numpy.ndarray, shapes (nx,), (ny,)
        The field grid [m].
    field_mask : numpy.ndarray of bool, shape (ny, nx)
        True at the P fluid points.
    field_modes : numpy.ndarray, shape (D, O)
        The first O POD modes on the fluid points (D = 2P for ``components``,
        P for ``speed``).
    field_mean : numpy.ndarray, shape (D,)
        The subtracted mean (zeros without ``pod.subtract_mean``).
    singular_values : numpy.ndarray, shape (r,)
        All singular values of the library.
    library_coefficients : numpy.ndarray, shape (M, O)
        Coefficients of the library snapshots.
    library_alpha, library_speed : numpy.ndarray, shape (M,)
        Their flow conditions [rad], [m/s].
    circulation : float
        Circulation of the flow for a body without a trailing edge [m^2/s]
        (0 for a Kutta body, whose circulation the Kutta condition sets).
    body : Body or None
        The robot body (None when read from a file).
    snapshots : SnapshotSet or None
        The training library (None when read from a file).
    pod : POD or None
        The fitted POD (None when read from a file).
    version : str
        lateralline version that built the model.
    created : str
        Creation time (ISO 8601, UTC).
    """

    scenario: Scenario
    layout: SensorLayout
    measurement: PressureDifferences
    noise: NoiseModel
    filter_lower: np.ndarray
    filter_upper: np.ndarray
    filter_points: np.ndarray
    filter_diffusion: np.ndarray
    mapping: object
    alpha_edges: np.ndarray
    speed_edges: np.ndarray
    credibility: float
    field_x: np.ndarray
    field_y: np.ndarray
    field_mask: np.ndarray
    field_modes: np.ndarray
    field_mean: np.ndarray
    singular_values: np.ndarray
    library_coefficients: np.ndarray
    library_alpha: np.ndarray
    library_speed: np.ndarray
    circulation: float = 0.0
    body: Body | None = None
    snapshots: SnapshotSet | None = None
    pod: POD | None = None
    version: str = ""
    created: str = ""

    @property
    def n_modes(self):
        """Number of estimated POD coefficients O."""
        return self.measurement.n_modes

    @property
    def n_sensors(self):
        """Number of sensors N."""
        return self.layout.n_sensors

    def make_filter(self):
        """A fresh grid filter over the stored grid (every study and live tracking make theirs here).

        Returns
        -------
        GridBayesFilter
            With a uniform prior over the stored grid.
        """
        return GridBayesFilter(
            self.measurement, self.filter_lower, self.filter_upper, self.filter_points, RandomWalk(self.filter_diffusion),
            residuals=residuals_of(self.scenario.health),
        )

    def make_parameters(self, filt):
        """The (alpha, Q) posterior summariser on a filter's nodes.

        Parameters
        ----------
        filt : GridBayesFilter
            A filter made by :meth:`make_filter`.

        Returns
        -------
        ParameterPosterior
        """
        return ParameterPosterior(filt.nodes, self.mapping, self.alpha_edges, self.speed_edges, self.credibility, spacing=filt.spacing_)

    def speed_field(self, coefficients):
        """Local flow speed on the field grid reconstructed from coefficients.

        Parameters
        ----------
        coefficients : array_like, shape (..., O)
            POD coefficients (e.g. an estimate's MAP).

        Returns
        -------
        numpy.ndarray, shape (..., ny, nx)
            Speed [m/s] at the fluid points, NaN inside the body.
        """
        c = np.asarray(coefficients, dtype=float)
        vec = self.field_mean + c @ self.field_modes.T
        if self.scenario.pod.formulation == "speed":
            speed = np.abs(vec)
        else:
            p = vec.shape[-1] // 2
            speed = np.hypot(vec[..., :p], vec[..., p:])
        out = np.full(c.shape[:-1] + self.field_mask.shape, np.nan)
        out[..., self.field_mask] = speed
        return out
