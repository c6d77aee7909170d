"""Mass properties of a robot: rotational inertia of a prism with the body's cross-section, and its added inertia."""

from __future__ import annotations

import numpy as np

from ..checks import check_number
from ..constants import WATER_DENSITY
from ..errors import ConfigError

__all__ = ["prism_inertia"]


def prism_inertia(outline, span, *, body_density=WATER_DENSITY, fluid_density=WATER_DENSITY):
    """Moment of inertia of a neutrally buoyant prism about the origin, plus added inertia.

    The body's part is the polar second moment of area of the cross-section
    (exact for the polygon) times density and span.  The added inertia in
    rotation is that of the ellipse with the same length and thickness,
    ``pi rho (a^2 - b^2)^2 / 8`` per unit span (semi-axes ``a``, ``b``): exact
    for an ellipse, an approximation for other sections.

    Parameters
    ----------
    outline : numpy.ndarray of complex, shape (n,)
        Closed counter-clockwise cross-section [m] (e.g. ``body.outline()``).
    span : float
        Extent of the prism normal to the plane [m].
    body_density, fluid_density : float
        [kg/m^3]

    Returns
    -------
    body : float
        Rigid-body inertia [kg m^2].
    added : float
        Added inertia [kg m^2].
    """
    span = check_number("span [m]", span, positive=True)
    z = np.asarray(outline, dtype=complex)
    x, y = z.real, z.imag
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    polar = ((x**2 + x * xn + xn**2 + y**2 + y * yn + yn**2) * cross).sum() / 12.0
    if not polar > 0:
        raise ConfigError("the outline must be a closed counter-clockwise polygon")
    a = 0.5 * (x.max() - x.min())
    b = 0.5 * (y.max() - y.min())
    added = np.pi * fluid_density * (a**2 - b**2) ** 2 / 8.0
    return float(body_density * polar * span), float(added * span)
