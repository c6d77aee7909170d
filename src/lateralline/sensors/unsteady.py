"""An unsteady measurement model: the tap pressure of the flow state *and* of the robot's own motion.

At a reduced frequency k = pi f c / Q of 0.4 the pressure a tap reads is not
the quasi-steady Bernoulli pressure of (alpha, Q).  The model here, for a
body pitching at the rate ``Omega`` (a gyro measures it) at speed Q:

``p_j = p_qs,j(alpha_e, Q) + g_j1 rho c Q Omega + g_j2 rho c^2 dOmega/dt``

* ``p_qs,j(alpha_e, Q)``: the quasi-steady pressure (the POD model of the
  flow coefficients) at the *effective* angle of the circulation,
  ``alpha_e = alpha + e_1 c Omega / Q + e_2 x_1 + e_3 x_2``: thin-aerofoil
  theory puts the circulation at the 3/4-chord downwash angle
  ``alpha + Omega d / Q`` (``d``: the pitch axis to the 3/4-chord point),
  lagged by the shed wake through Wagner's function;
* ``x_1, x_2`` [rad]: the two lag states of the wake's memory, R. T. Jones'
  two-term indicial approximation of Wagner's function,
  ``Phi(s) = 1 - A_1 exp(-b_1 s) - A_2 exp(-b_2 s)`` (``s = 2 Q t / c``
  semichords): ``dx_i/dt = -b_i (2Q/c) x_i + A_i d alpha_34/dt``; thin-
  aerofoil theory gives ``e = (d/c, -1, -1)``.  The lag states are driven by
  the body rate alone (``d alpha_34/dt = Omega + d dOmega/dt / Q`` in a
  steady stream), so they are propagated exactly from the known input;
* ``g_j1, g_j2``: the body-motion pressure (the rotating frame's relative
  velocity) and the added-mass pressure (``rho dphi/dt`` of the rotation).

``e`` (3) and ``g`` (N, 2) are identified from unsteady panel runs of
*training* motions (:func:`identify_tap_model`).
:class:`UnsteadyPressureDifferences` wraps the quasi-steady
:class:`~lateralline.sensors.PressureDifferences` behind the same
measurement-model protocol.  Its filter state is the flow coefficients of
the effective flow: :meth:`~UnsteadyPressureDifferences.observe` removes the
predicted motion pressure from the readings (the filters' fixed-grid
predictions stay valid) and ``alpha_shift_`` (``alpha_e - alpha``) turns the
effective angle back into the body's.  With ``Omega = 0`` from the start it
is exactly the quasi-steady model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bodies import from_conformal, panel_body
from ..bodies.panel import PanelBody
from ..errors import ConfigError
from ..flow.potential import gauge_pressure
from ..flow.unsteady import Harmonic, RigidMotion
from ..flow.unsteady_solver import simulate_unsteady

__all__ = ["JONES_WAGNER", "wagner_jones", "UnsteadyTapModel", "UnsteadyPressureDifferences", "identify_tap_model",
           "sample_rates", "lag_step", "robot_panels", "build_tap_model"]

#: R. T. Jones' (1940) two-state approximation of Wagner's function: (A_1, b_1, A_2, b_2), b per semichord.
JONES_WAGNER = (0.165, 0.0455, 0.335, 0.3)


def wagner_jones(s):
    """Jones' two-state approximation of Wagner's indicial lift function.

    Parameters
    ----------
    s : array_like, shape (...)
        Distance travelled since the step [semichords], ``s = 2 Q t / c``.

    Returns
    -------
    numpy.ndarray, shape (...)
        ``Phi(s)`` (0.5 at ``s = 0``, tending to 1).
    """
    a1, b1, a2, b2 = JONES_WAGNER
    s = np.asarray(s, dtype=float)
    return 1.0 - a1 * np.exp(-b1 * s) - a2 * np.exp(-b2 * s)


def lag_step(x, dt, d_alpha34, speed, chord):
    """The lag states after one step with the change ``d_alpha34`` spread evenly over it (exact for that input).

    Parameters
    ----------
    x : numpy.ndarray, shape (2,)
        Lag states at the start [rad].
    dt : float
        Step [s], positive.
    d_alpha34 : float
        Change of the 3/4-chord angle over the step [rad].
    speed, chord : float
        Q [m/s] and c [m].

    Returns
    -------
    numpy.ndarray, shape (2,)
        [rad]
    """
    a1, b1, a2, b2 = JONES_WAGNER
    beta = np.array([b1, b2]) * 2.0 * speed / chord  # [1/s]
    e = np.exp(-beta * dt)
    return e * x + np.array([a1, a2]) * (d_alpha34 / dt) * (1.0 - e) / beta


def sample_rates(turn, dt):
    """Body rate and its derivative at the sample instants from the mean rates over the sample intervals.

    Parameters
    ----------
    turn : numpy.ndarray, shape (T,)
        Mean body rate over each interval ending at sample k [rad/s] (0 at k = 0).
    dt : float
        Sample interval [s].

    Returns
    -------
    omega, omega_dot : numpy.ndarray, shape (T,)
        ``1.5 turn_k - 0.5 turn_{k-1}`` [rad/s] and ``(turn_k - turn_{k-1}) / dt`` [rad/s^2].
    """
    prev = np.concatenate([[0.0], turn[:-1]])
    return 1.5 * turn - 0.5 * prev, (turn - prev) / dt


@dataclass(frozen=True, eq=False)
class UnsteadyTapModel:
    """The identified unsteady part of the tap pressure: the effective-angle shift and the motion pressures.

    Parameters
    ----------
    shift : numpy.ndarray, shape (3,)
        ``e``: ``alpha_e - alpha = e_1 c Omega / Q + e_2 x_1 + e_3 x_2`` (dimensionless).
    gains : numpy.ndarray, shape (N, 2)
        ``g``: per tap, the pressure per unit of ``rho c Q Omega`` and of ``rho c^2 dOmega/dt``.
    chord : float
        Chord c [m].
    lever : float
        Distance from the pitch axis aft to the 3/4-chord point, d [m].
    speed : float
        Reference forward speed Q of the model [m/s] (the scenario's).
    density : float
        Fluid density [kg/m^3].
    training : tuple of (float, float)
        The training motions, (amplitude [deg], frequency [Hz]) each.
    fit_rms : float
        RMS tap-pressure residual over the training samples [Pa].
    """

    shift: np.ndarray
    gains: np.ndarray
    chord: float
    lever: float
    speed: float
    density: float
    training: tuple = ()
    fit_rms: float = float("nan")

    def angle_features(self, omega, lag):
        """The features of the effective-angle shift.

        Parameters
        ----------
        omega : float or numpy.ndarray, shape (...)
            Body rate [rad/s].
        lag : numpy.ndarray, shape (..., 2)
            Lag states [rad].

        Returns
        -------
        numpy.ndarray, shape (..., 3)
            ``(c Omega / Q, x_1, x_2)`` [rad].
        """
        lag = np.asarray(lag, dtype=float)
        return np.stack([self.chord * np.asarray(omega, dtype=float) / self.speed, lag[..., 0], lag[..., 1]], axis=-1)

    def motion_features(self, omega, omega_dot):
        """The features of the motion pressures.

        Parameters
        ----------
        omega, omega_dot : float or numpy.ndarray, shape (...)
            Body rate [rad/s] and its derivative [rad/s^2].

        Returns
        -------
        numpy.ndarray, shape (..., 2)
            ``(rho c Q Omega, rho c^2 dOmega/dt)`` [Pa].
        """
        rho, c = self.density, self.chord
        return np.stack([rho * c * self.speed * np.asarray(omega, dtype=float),
                         rho * c * c * np.asarray(omega_dot, dtype=float)], axis=-1)

    def lag_history(self, turn, dt):
        """Body rates and lag states at every sample of a rate history.

        Parameters
        ----------
        turn : numpy.ndarray, shape (T,)
            Mean body rate over each interval ending at sample k [rad/s] (0 at k = 0).
        dt : float
            Sample interval [s].

        Returns
        -------
        omega, omega_dot : numpy.ndarray, shape (T,)
            As :func:`sample_rates`.
        lag : numpy.ndarray, shape (T, 2)
            [rad], zero at sample 0 (the robot cruised steadily before).
        """
        turn = np.asarray(turn, dtype=float)
        omega, omega_dot = sample_rates(turn, dt)
        lag = np.zeros((omega.size, 2))
        for k in range(1, omega.size):
            d34 = turn[k] * dt + self.lever / self.speed * (omega[k] - omega[k - 1])
            lag[k] = lag_step(lag[k - 1], dt, d34, self.speed, self.chord)
        return omega, omega_dot, lag


class UnsteadyPressureDifferences:
    """The quasi-steady measurement model plus the pressure of the body's motion and of the wake's memory.

    Same protocol as :class:`~lateralline.sensors.PressureDifferences`
    (``observe``, ``predict``, ``jacobian``, ``whitener``, ``output_mask``)
    over the coefficients of the effective flow; it keeps the known input's
    state (body rate, lag states), advanced by :meth:`advance` once per
    sample before the update.

    Parameters
    ----------
    base : PressureDifferences
        The quasi-steady model of the flow coefficients.
    taps : UnsteadyTapModel
        The identified unsteady part of the N sensors' pressures.

    Attributes
    ----------
    lag_ : numpy.ndarray, shape (2,)
        The lag states [rad].
    offset_ : numpy.ndarray, shape (N,)
        The motion pressure removed from the readings [Pa].
    alpha_shift_ : float
        ``alpha_e - alpha`` [rad]: subtract it from the effective flow's angle.
    """

    def __init__(self, base, taps: UnsteadyTapModel):
        if taps.gains.shape != (base.n_sensors, 2):
            raise ConfigError(f"the unsteady tap model has gains for {taps.gains.shape[0]} sensors, the measurement {base.n_sensors}")
        self.base, self.taps = base, taps
        self.n_modes, self.n_sensors, self.n_outputs = base.n_modes, base.n_sensors, base.n_outputs
        self.reset()

    def reset(self):
        """Back to a robot that has not moved: zero rate and lag states."""
        self._turn_prev, self._omega_prev = 0.0, 0.0
        self.lag_ = np.zeros(2)
        self.offset_ = np.zeros(self.n_sensors)
        self.alpha_shift_ = 0.0

    def advance(self, dt, turn):
        """Advance the input state over one sample interval.

        Parameters
        ----------
        dt : float
            Sample interval [s]; nothing changes unless positive.
        turn : float or None
            Mean body rate over the interval [rad/s] (the gyro's; None: 0).

        Raises
        ------
        ConfigError
            If ``turn`` is not a finite number.
        """
        try:
            turn = 0.0 if turn is None else float(turn)
        except (TypeError, ValueError):
            raise ConfigError(f"body rate must be a number of rad/s, got {turn!r}") from None
        if not np.isfinite(turn):
            raise ConfigError(f"body rate must be a finite number of rad/s, got {turn!r}")
        if not dt > 0:
            return
        t = self.taps
        omega = 1.5 * turn - 0.5 * self._turn_prev
        omega_dot = (turn - self._turn_prev) / dt
        self.lag_ = lag_step(self.lag_, dt, turn * dt + t.lever / t.speed * (omega - self._omega_prev), t.speed, t.chord)
        self._turn_prev, self._omega_prev = turn, omega
        self.offset_ = t.gains @ t.motion_features(omega, omega_dot)
        self.alpha_shift_ = float(t.shift @ t.angle_features(omega, self.lag_))

    def observe(self, readings):
        """Outputs of one sample's readings (shape (N,)) less the predicted motion pressure, shape (K,)."""
        return self.base.observe(np.asarray(readings, dtype=float) - self.offset_)

    def predict(self, coefficients):
        """Quasi-steady outputs of coefficients, shape (..., O) -> (..., K)."""
        return self.base.predict(coefficients)

    def jacobian(self, coefficients):
        """``dz / dLambda`` at one point, shape (O,) -> (K, O)."""
        return self.base.jacobian(coefficients)

    def whitener(self, available=None):
        """The quasi-steady model's whitener ``W`` (R, K) of the available outputs."""
        return self.base.whitener(available)

    def output_mask(self, readings_ok):
        """The outputs (K,) that use only the readings marked available (N,)."""
        return self.base.output_mask(readings_ok)


def _fit(alpha, p, omega, omega_dot, lag, basis, model, iterations=4):
    """Gauss-Newton fit of the shift ``e`` (shared) and the gains ``g`` (per tap) to tap pressures ``p`` (T, N)."""
    speed, rho = model.speed, model.density
    fa, fm = model.angle_features(omega, lag), model.motion_features(omega, omega_dot)
    n = p.shape[1]

    def qs(a):
        w = speed * (np.cos(a)[:, None] * basis[0] + np.sin(a)[:, None] * basis[1])
        return gauge_pressure(np.abs(w), speed, rho)

    e = np.array([model.lever / model.chord, -1.0, -1.0])
    g = np.zeros((n, 2))
    for _ in range(iterations):
        ae = alpha + fa @ e
        r = p - qs(ae) - fm @ g.T
        slope = (qs(ae + 1e-5) - qs(ae - 1e-5)) / 2e-5  # (T, N) [Pa/rad]
        rows = [np.hstack([slope[:, [j]] * fa] + [fm if i == j else np.zeros_like(fm) for i in range(n)]) for j in range(n)]
        step, *_ = np.linalg.lstsq(np.vstack(rows), r.T.ravel(), rcond=None)
        e, g = e + step[:3], g + step[3:].reshape(n, 2)
    rms = float(np.sqrt(np.mean((p - qs(alpha + fa @ e) - fm @ g.T) ** 2)))
    return e, g, rms


def identify_tap_model(body, sensor_theta, training, *, speed, pivot, density, sample_rate, duration=None,
                       steps_per_sample=4, progress=None):
    """Identify the unsteady tap model from unsteady panel runs of training pitch motions.

    Each training motion ``alpha(t) = A sin(2 pi f t)`` about ``pivot`` at
    constant ``speed`` is run by the unsteady panel method (from steady cruise
    at ``alpha(0)``); the tap pressures are fitted (Gauss-Newton, from the
    thin-aerofoil values of ``e``) by the steady panel pressure at the
    effective angle plus the motion pressures, with the features built from
    the sampled motion as the filter builds them from the gyro.

    Parameters
    ----------
    body : PanelBody
        The robot's panels (a sharp trailing edge).
    sensor_theta : numpy.ndarray, shape (N,)
        The sensors' surface parameters on ``body`` [rad].
    training : sequence of (float, float)
        (amplitude [deg], frequency [Hz]) of each training motion.
    speed : float
        Forward speed [m/s].
    pivot : complex
        Pitch axis [m] (body frame).
    density : float
        [kg/m^3]
    sample_rate : float
        Sensor sample rate [Hz].
    duration : float, optional
        Per run [s] (default 1.25 periods, at least 4 s).
    steps_per_sample : int
        Panel-method time steps per sample.
    progress : callable, optional
        ``progress(k, n)`` after each training run.

    Returns
    -------
    UnsteadyTapModel
    """
    x = body.nodes.real
    chord = float(np.ptp(x))
    lever = float(x.min() + 0.75 * chord - complex(pivot).real)
    th = np.asarray(sensor_theta, dtype=float)
    basis = body.surface_basis(th)
    dt = 1.0 / sample_rate
    training = tuple((float(a), float(f)) for a, f in training)
    model = UnsteadyTapModel(np.zeros(3), np.zeros((th.size, 2)), chord, lever, float(speed), float(density), training)
    cols = {"alpha": [], "p": [], "omega": [], "omega_dot": [], "lag": []}
    for i, (amp, freq) in enumerate(training):
        n = int(np.floor((max(4.0, 1.25 / freq) if duration is None else duration) * sample_rate + 1e-9))
        motion = RigidMotion(alpha=Harmonic(amplitude=np.radians(amp), frequency=freq), speed=Harmonic(mean=speed), pivot=complex(pivot))
        keep = steps_per_sample * np.arange(1, n + 1)
        run = simulate_unsteady(body, motion, dt / steps_per_sample, int(keep[-1]), start="steady", density=density, keep=keep)
        alpha = np.radians(amp) * np.sin(2.0 * np.pi * freq * np.arange(n + 1) * dt)
        w0 = speed * basis[0]  # sample 0: the steady cruise at alpha(0) = 0
        cols["p"].append(np.vstack([gauge_pressure(np.abs(w0), speed, density), run.pressure_at(th)[keep - 1]]))
        omega, omega_dot, lag = model.lag_history(np.concatenate([[0.0], np.diff(alpha) / dt]), dt)
        for key, val in zip(("alpha", "omega", "omega_dot", "lag"), (alpha, omega, omega_dot, lag)):
            cols[key].append(val)
        if progress is not None:
            progress(i + 1, len(training))
    alpha, p, omega, omega_dot, lag = (np.concatenate(cols[k]) for k in ("alpha", "p", "omega", "omega_dot", "lag"))
    e, g, rms = _fit(alpha, p, omega, omega_dot, lag, basis, model)
    return UnsteadyTapModel(e, g, chord, lever, float(speed), float(density), training, rms)


def robot_panels(body, sc):
    """The robot's panels and pitch axis for the unsteady panel method (truth and identification alike).

    Parameters
    ----------
    body : Body
        A contour body (its own panels) or a conformal body (``truth.panels``
        panels on its outline).
    sc : Scenario
        Uses ``truth.panels`` and ``truth.pivot_fraction``.

    Returns
    -------
    panels : PanelBody
    pivot : complex
        On the chord line at ``truth.pivot_fraction`` of the chord from the head [m].
    """
    panels = body if isinstance(body, PanelBody) else panel_body(from_conformal(body), n_panels=sc.truth.panels)
    x = panels.nodes.real
    head = panels.nodes[int(np.argmin(x))]
    return panels, complex(x.min() + sc.truth.pivot_fraction * np.ptp(x), head.imag)


def build_tap_model(sc, body, sensor_z, progress=None):
    """The unsteady tap model of ``filter.model = "unsteady"``, from the scenario's training motions.

    Parameters
    ----------
    sc : Scenario
        Uses ``filter.unsteady_training``, ``motion.speed_m_s`` and
        ``motion.sample_rate_hz``, ``fluid.density_kg_m3`` and the
        ``truth`` panel settings (:func:`robot_panels`).
    body : Body
        The robot.
    sensor_z : numpy.ndarray of complex, shape (N,)
        Sensor positions [m].
    progress : callable, optional
        ``progress(k, n)`` after each training run.

    Returns
    -------
    UnsteadyTapModel

    Raises
    ------
    ConfigError
        For an empty training set or a non-positive amplitude or frequency.
    """
    training = [tuple(map(float, m)) for m in sc.filter.unsteady_training]
    if not training:
        raise ConfigError("filter.model = 'unsteady' needs at least one filter.unsteady_training motion [amplitude_deg, frequency_hz]")
    for amp, freq in training:
        if not (amp > 0 and freq > 0 and np.isfinite(amp + freq)):
            raise ConfigError(f"filter.unsteady_training motion [{amp:g}, {freq:g}]: amplitude [deg] and frequency [Hz] must be positive")
    panels, pivot = robot_panels(body, sc)
    return identify_tap_model(panels, panels.angles_from_coordinates(sensor_z), training, speed=sc.motion.speed_m_s, pivot=pivot,
                              density=sc.fluid.density_kg_m3, sample_rate=sc.motion.sample_rate_hz,
                              steps_per_sample=sc.truth.steps_per_sample, progress=progress)
