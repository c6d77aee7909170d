"""The offline model: one robot's reduced-order model, sensors, filter settings and mapping, in one frozen type.

It sits below both its users: the live stage (:class:`~lateralline.estimation.live.Estimator`)
reads it, the file layer (:mod:`lateralline.io.model_file`) stores it, and
:mod:`lateralline.offline` builds it from a scenario.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bodies import Body
from ..errors import ConfigError
from ..flow.snapshots import SnapshotSet
from ..pod import POD
from ..scenario import Scenario, filter_kind
from ..sensors import NoiseModel, PressureDifferences, SensorLayout
from ..sensors.unsteady import UnsteadyPressureDifferences
from .dynamics import KnownRotation
from .health import residuals_of
from .parameters import ParameterPosterior
from .registry import make_filter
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
    dynamics : LinearDynamics or None
        Coefficient dynamics fitted from time-resolved data, the transition
        of ``filter.motion = "linear"`` (None otherwise).
    unsteady : UnsteadyTapModel or None
        The identified unsteady tap model of ``filter.model = "unsteady"``
        (:func:`lateralline.sensors.unsteady.build_tap_model`; None otherwise).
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
    calibration : SensorCalibration or None
        Per-sensor tare, noise and hydrostatic head from ``lateralline
        calibrate`` (the estimator subtracts the tare from every reading;
        ``noise`` then holds the measured noise); None if not calibrated.

    Examples
    --------
    >>> import lateralline as ll
    >>> sc = ll.load_scenario("joukowski", ["mapping.kind='interpolation'", "field.nx=41", "field.ny=21"])  # coarse: under a second
    >>> model = ll.build_model(sc)   # an OfflineModel
    >>> print(type(model).__name__, model.scenario.name, model.layout.n_sensors, "sensors")
    OfflineModel joukowski 4 sensors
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
    dynamics: object | None = None
    unsteady: object | None = None
    body: Body | None = None
    snapshots: SnapshotSet | None = None
    pod: POD | None = None
    version: str = ""
    created: str = ""
    calibration: object | None = None

    @property
    def n_modes(self):
        """Number of estimated POD coefficients O."""
        return self.measurement.n_modes

    @property
    def n_sensors(self):
        """Number of sensors N."""
        return self.layout.n_sensors

    def make_transition(self):
        """The filter's transition model, by ``filter.motion``.

        Returns
        -------
        TransitionModel
            ``"random_walk"``: :class:`RandomWalk` of ``filter_diffusion``;
            ``"rotation"``: :class:`~lateralline.estimation.KnownRotation`
            fitted on the library, with that random walk for the rest;
            ``"linear"``: the stored :attr:`dynamics`.

        Raises
        ------
        ConfigError
            For ``"rotation"`` on coefficients that do not rotate (``speed``
            formulation), or ``"linear"`` without fitted dynamics.
        """
        motion = self.scenario.filter.motion
        if motion == "rotation":
            return KnownRotation.fit(self.library_coefficients, self.library_alpha, self.library_speed, self.filter_diffusion)
        if motion == "linear":
            if self.dynamics is None:
                raise ConfigError("filter.motion = 'linear' needs coefficient dynamics fitted from time-resolved snapshots "
                                  "(LinearDynamics.fit, stored in the model as `dynamics`); this model has none")
            return self.dynamics
        return RandomWalk(self.filter_diffusion)

    @property
    def branch(self):
        """The side of ``D(Lambda) = D(-Lambda)`` the library's coefficients occupy, shape (O,), or None.

        The mean library coefficient direction when no mean was subtracted
        (the forms are then homogeneous) and every library snapshot lies on
        its positive side; None otherwise.
        """
        if self.scenario.pod.subtract_mean:
            return None
        c = np.asarray(self.library_coefficients, dtype=float)
        b = c.mean(axis=0)
        return b / np.linalg.norm(b) if np.all(c @ b > 0) else None

    def make_filter(self):
        """A fresh filter of kind ``filter.kind`` (every study and live tracking make theirs here).

        Returns
        -------
        Filter
            By default (``"auto"``, :func:`lateralline.scenario.filter_kind`)
            the windowed exact :class:`~lateralline.estimation.GridBayesFilter`
            over the stored grid at 1-2 modes, the particle filter at more,
            with its prior (uniform over the stored bounds).  With ``filter.model = "unsteady"`` its
            measurement model is a fresh
            :class:`~lateralline.sensors.unsteady.UnsteadyPressureDifferences`
            (it keeps the body rate's input state).

        Raises
        ------
        ConfigError
            For ``filter.model = "unsteady"`` without an identified tap model.
        """
        measurement = self.measurement
        if self.scenario.filter.model == "unsteady":
            if self.unsteady is None:
                raise ConfigError("filter.model = 'unsteady' needs the unsteady tap model identified by build_model "
                                  "(a model file does not keep it yet): rebuild the model from the scenario")
            measurement = UnsteadyPressureDifferences(self.measurement, self.unsteady)
        kind = filter_kind(self.scenario.filter.kind, self.n_modes)[0]  # "auto" if the scenario was not resolved
        return make_filter(kind, measurement, self.filter_lower, self.filter_upper, self.filter_points,
                           self.make_transition(), self.scenario.filter, self.branch, residuals_of(self.scenario.health))

    def make_parameters(self, filt=None):
        """The (alpha, Q) summariser of a filter's posterior points.

        Parameters
        ----------
        filt : Filter, optional
            The filter (unused: the summary reads its ``posterior_points()`` each step).

        Returns
        -------
        ParameterPosterior
        """
        return ParameterPosterior(self.mapping, self.alpha_edges, self.speed_edges, self.credibility)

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
