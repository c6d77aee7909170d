"""The robot's shape: what every later stage may ask of a body, and the bodies lateralline builds.

A body is anything that satisfies :class:`Body` (a structural protocol: no
base class to inherit): the closed-form conformal bodies
(:mod:`~lateralline.bodies.conformal`: circle, Joukowski foil) and the panel
bodies of any contour (:mod:`~lateralline.bodies.panel`, contours from
:mod:`~lateralline.bodies.contour`).  Points on the surface are addressed by
a surface parameter ``theta`` [rad]: the circle-plane polar angle of a
conformal body, ``2 pi`` times the arc-length fraction from the tail of a
panel body.  Body frame: ``x`` from the head to the tail, metres.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from ..errors import ConfigError
from .conformal import ConformalBody, circle, joukowski_foil, kutta_circulation, solve_joukowski_parameters
from .contour import Contour, from_conformal, load_contour, make_contour, naca4, read_contour
from .inertia import prism_inertia
from .panel import PanelBody, PanelSolution, panel_body

__all__ = [
    "Body", "make_body",
    "ConformalBody", "circle", "joukowski_foil", "kutta_circulation", "solve_joukowski_parameters",
    "Contour", "from_conformal", "load_contour", "make_contour", "naca4", "read_contour",
    "PanelBody", "PanelSolution", "panel_body", "prism_inertia",
]


@runtime_checkable
class Body(Protocol):
    """What the flow, sensor and estimation stages use of a body.

    Attributes
    ----------
    name : str
        Shown in reports.
    length : float
        Characteristic length (chord or diameter) [m].
    kutta : bool
        Whether a sharp trailing edge fixes the circulation (Kutta condition).
    trailing_edge_angle : float or None
        Surface parameter of the trailing edge [rad]; None for a blunt body.
    """

    name: str
    length: float
    kutta: bool

    @property
    def trailing_edge_angle(self): ...

    def surface_point(self, theta):
        """Surface points ``x + iy`` [m] at surface parameters ``theta`` [rad], same shape."""

    def outline(self, n=400):
        """Closed outline, complex, counter-clockwise [m]."""

    def contains(self, z):
        """Boolean mask of the points ``z`` (complex [m]) strictly inside the body."""

    def angles_from_coordinates(self, z):
        """Surface parameters [rad] of points given by coordinates that lie on the surface."""

    def field_basis(self, z):
        """The three basis complex velocities at field points, shape ``(3,) + z.shape``."""

    def surface_basis(self, theta):
        """The three basis complex velocities on the surface, shape ``(3,) + theta.shape``."""


def make_body(section) -> Body:
    """The body a scenario's ``body`` section describes.

    Parameters
    ----------
    section : lateralline.scenario.sections.BodySection
        ``kind`` ``"joukowski"`` (``chord_m``, ``thickness_m`` [m]),
        ``"circle"`` (``diameter_m`` [m]) or ``"contour"`` (``contour``: a
        coordinate file, a NACA code or a built-in shape; ``n_panels``;
        scaled to ``chord_m`` [m]).

    Returns
    -------
    Body
        A :class:`ConformalBody` or a :class:`PanelBody`.

    Raises
    ------
    ConfigError
        If ``kind = "contour"`` has no contour, or the kind is unknown.
    GeometryError
        If the dimensions or the contour are invalid.

    Examples
    --------
    >>> import lateralline as ll
    >>> body = ll.make_body(ll.Scenario().body)   # the default Joukowski foil
    >>> print(type(body).__name__, body.name, f"{body.length:.3f} m long")
    ConformalBody joukowski 0.192 m long
    """
    if section.kind == "joukowski":
        return joukowski_foil(section.chord_m, section.thickness_m)
    if section.kind == "circle":
        return circle(section.diameter_m)
    if section.kind == "contour":
        if not section.contour:
            raise ConfigError(
                "body.kind = 'contour' needs body.contour (a coordinate file, a NACA code such as NACA0012, or circle, joukowski, fish)"
            )
        return panel_body(section.contour, section.n_panels, chord=section.chord_m)
    raise ConfigError(f"body.kind must be 'circle', 'joukowski' or 'contour', got {section.kind!r}")
