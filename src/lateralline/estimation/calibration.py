"""Sensor calibration from a recording at rest: per-sensor offsets (tare), noise and the hydrostatic head.

A recording in still water with the robot held still holds, for sensor i,
``p_i(t) = c_i + e_i(t)``: a constant ``c_i`` (the sensor's own zero error,
the hydrostatic head ``rho g d_i`` of its depth ``d_i`` and, for an absolute
sensor, the atmosphere) and noise ``e_i`` of standard deviation
``sigma_i``.  :func:`calibrate` estimates ``c_i`` by the mean (the *tare*,
subtracted from every later reading by the estimator), ``sigma_i`` by the
sample standard deviation (the likelihood's noise), and, given the depths,
splits the tare into the hydrostatic head and the sensor's own offset
``b_i = c_i - rho g d_i`` (what a drift of the sensor shows between two
calibrations).  Subtracting the whole tare also removes the difference of
hydrostatic head between sensors mounted at different depths, as long as
the robot keeps the attitude it had during the recording; a common change
of depth cancels in the pressure differences the estimator uses.

A recording that is not at rest is refused (one line, naming the sensor):
its readings are split into :data:`REST_BLOCKS` consecutive blocks and the
spread of the block means is tested against the within-block noise (an F
test at false-refusal probability :data:`REST_PROBABILITY`): a flow that
changes, a robot that moves, or a sensor that drifts shows as block means
that differ beyond noise.  A steady flow is not told from still water by
the readings alone: record in still water.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import f as f_distribution

from ..constants import WATER_DENSITY
from ..errors import StreamError

__all__ = ["SensorCalibration", "calibrate", "GRAVITY", "REST_BLOCKS", "REST_PROBABILITY", "MIN_REST_SAMPLES"]

#: standard gravity [m/s^2]
GRAVITY = 9.80665
#: consecutive blocks of the at-rest test
REST_BLOCKS = 10
#: probability that a recording truly at rest is refused (per sensor)
REST_PROBABILITY = 1e-6
#: fewest readings per sensor
MIN_REST_SAMPLES = 50


@dataclass(frozen=True, eq=False)
class SensorCalibration:
    """Per-sensor calibration of one robot, from a recording at rest.

    Parameters
    ----------
    offset_pa : numpy.ndarray, shape (N,)
        The tare: the mean reading at rest [Pa], subtracted from every reading.
    sigma_pa : numpy.ndarray, shape (N,)
        Noise standard deviation per sensor [Pa].
    hydrostatic_pa : numpy.ndarray, shape (N,)
        ``rho g d_i`` of the given depths [Pa] (zeros without depths); part of ``offset_pa``.
    depth_m : numpy.ndarray, shape (N,)
        The sensors' depths below the free surface during the recording [m] (zeros if not given).
    samples : int
        Readings per sensor used (the smallest count).
    source : str
        Where the recording came from.
    """

    offset_pa: np.ndarray
    sigma_pa: np.ndarray
    hydrostatic_pa: np.ndarray
    depth_m: np.ndarray
    samples: int = 0
    source: str = ""

    @property
    def sensor_offset_pa(self):
        """Each sensor's own zero error ``offset - rho g d`` [Pa], shape (N,)."""
        return self.offset_pa - self.hydrostatic_pa

    def apply(self, pressures):
        """Readings with the tare removed.

        Parameters
        ----------
        pressures : array_like, shape (N,)
            Raw readings [Pa] (NaN missing).

        Returns
        -------
        numpy.ndarray, shape (N,)
            ``pressures - offset_pa`` [Pa].
        """
        return np.asarray(pressures, dtype=float) - self.offset_pa


def _rest_test(x, sensor):
    """Refuse a sensor's readings ``x`` (n,) whose block means differ beyond noise; returns the within-block variance."""
    n = x.size // REST_BLOCKS * REST_BLOCKS
    blocks = x[:n].reshape(REST_BLOCKS, -1)
    m = blocks.shape[1]
    within = float(np.sum((blocks - blocks.mean(axis=1, keepdims=True)) ** 2) / (n - REST_BLOCKS))
    if not within > 0:
        raise StreamError(f"sensor {sensor} reads the same value throughout the recording: stuck, or quantised "
                          "coarser than its noise; calibrate needs its noise")
    means = blocks.mean(axis=1)
    stat = m * float(np.sum((means - means.mean()) ** 2)) / (REST_BLOCKS - 1) / within
    p = float(f_distribution.sf(stat, REST_BLOCKS - 1, n - REST_BLOCKS))
    if p < REST_PROBABILITY:
        raise StreamError(
            f"the recording is not at rest: sensor {sensor}'s mean moves by {np.ptp(means):.3g} Pa over it "
            f"({REST_BLOCKS} blocks; noise alone moves it by about {2 * np.sqrt(within / m):.2g} Pa); "
            "record in still water with the robot held still"
        )
    return within


def calibrate(pressures, density=WATER_DENSITY, depths=None, source=""):
    """Offsets, noise and hydrostatic head of each sensor from readings at rest.

    Parameters
    ----------
    pressures : array_like, shape (T, N)
        The readings of the N sensors at T instants, in time order [Pa]
        (NaN missing).
    density : float
        Water density [kg/m^3], for the hydrostatic head.
    depths : array_like, shape (N,), optional
        Each sensor's depth below the free surface during the recording [m].
    source : str
        Where the recording came from (kept in the calibration).

    Returns
    -------
    SensorCalibration

    Raises
    ------
    StreamError
        If a sensor has fewer than :data:`MIN_REST_SAMPLES` readings, reads
        one value throughout, or the recording is not at rest.
    """
    p = np.asarray(pressures, dtype=float)
    if p.ndim != 2:
        raise StreamError(f"calibration readings must be a (T, N) array, got shape {p.shape}")
    n = p.shape[1]
    d = np.zeros(n) if depths is None else np.asarray(depths, dtype=float).ravel()
    if d.size != n or not np.all(np.isfinite(d)):
        raise StreamError(f"--depths must give {n} finite depths [m] (one per sensor), got {np.asarray(depths).tolist()}")
    offset, sigma, counts = np.empty(n), np.empty(n), []
    for i in range(n):
        x = p[:, i][np.isfinite(p[:, i])]
        if x.size < MIN_REST_SAMPLES:
            raise StreamError(f"sensor {i + 1} has {x.size} readings in the recording; calibrate needs at least {MIN_REST_SAMPLES}")
        _rest_test(x, i + 1)
        offset[i], sigma[i] = float(np.mean(x)), float(np.std(x, ddof=1))
        counts.append(x.size)
    return SensorCalibration(offset_pa=offset, sigma_pa=sigma, hydrostatic_pa=density * GRAVITY * d, depth_m=d,
                             samples=int(min(counts)), source=str(source))
