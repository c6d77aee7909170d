"""The mapping comparison of the thesis' section 3.2: networks of several sizes against the exact interpolation baseline."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..estimation import OfflineModel, rmse_report
from ..flow import generate_library
from ..offline import build_grid, build_mapping, build_reduced_model, circulation_of, resolve_scenario
from ..scenario import Scenario

__all__ = ["MappingComparison", "off_library_set", "run_mapping_study"]


@dataclass(frozen=True, eq=False)
class MappingComparison:
    """Accuracy of the coefficient -> (alpha, Q) mappings (README table of section 3.2).

    Parameters
    ----------
    scenario : Scenario
        The settings of the study.
    formulation : str
        POD formulation of the inputs.
    n_modes : int
        Number of coefficients O fed to the mappings.
    hidden : numpy.ndarray of int, shape (H,)
        Hidden-layer sizes compared.
    errors : dict
        ``errors[name][split]`` is a dict of RMS errors ``alpha_deg`` [deg]
        and ``speed_m_s`` [m/s]; names ``"mlp-<H>"`` and ``"interpolation"``,
        splits ``train``, ``validation``, ``test`` (library samples held out
        by the network's split) and ``off_library`` (random flow conditions
        between the library's nodes, new to every mapping).
    epochs : dict
        Levenberg-Marquardt epochs of each network.
    n_off_library : int
        Number of off-library test conditions.
    pod : POD
        The fitted model whose coefficients are mapped.
    mapping : object
        The scenario's own mapping (``mapping.kind``, ``mapping.hidden``), fitted.
    """

    scenario: Scenario
    formulation: str
    n_modes: int
    hidden: np.ndarray
    errors: dict
    epochs: dict
    n_off_library: int
    pod: object = None
    mapping: object = None

    def summary(self):
        """The comparison as a JSON-ready dict (what ``lateralline mapping --json`` prints).

        Returns
        -------
        dict
            ``errors`` (per mapping and split, RMS ``alpha_deg`` and
            ``speed_m_s``), ``epochs``, ``n_off_library`` and the settings.
        """
        return {
            "scenario": self.scenario.name, "formulation": self.formulation, "n_modes": self.n_modes,
            "errors": self.errors, "epochs": self.epochs, "n_off_library": self.n_off_library,
        }


def off_library_set(sc: Scenario, pod, body, layout, n, rng):
    """Random flow conditions inside the library's box and their true POD coefficients.

    Parameters
    ----------
    sc : Scenario
    pod : POD
    body : ConformalBody
    layout : SensorLayout
    n : int
        Number of conditions.
    rng : numpy.random.Generator

    Returns
    -------
    coefficients : numpy.ndarray, shape (n, O)
        Projection of the closed-form field on the first ``pod.n_modes`` modes.
    alpha : numpy.ndarray, shape (n,)
        [rad]
    speed : numpy.ndarray, shape (n,)
        [m/s]
    """
    lib = sc.library
    q = rng.uniform(lib.speed_min_m_s, lib.speed_max_m_s, n)
    a = np.radians(rng.uniform(lib.alpha_min_deg, lib.alpha_max_deg, n))
    snaps = generate_library(body, build_grid(sc), q, a, layout.theta, circulation=circulation_of(sc, body))
    return pod.transform(pod.field_vectors(snaps.u, snaps.v), sc.pod.n_modes), a, q


def run_mapping_study(sc: Scenario, progress=None, model: OfflineModel | None = None) -> MappingComparison:
    """Train networks of each size in ``mapping.compare_hidden`` and the interpolation baseline.

    Parameters
    ----------
    sc : Scenario
        Uses the body, library, POD and ``mapping`` sections.
    progress : callable, optional
        ``progress(k, n)`` after each mapping trained.
    model : OfflineModel, optional
        An offline model of this scenario already built: its library and POD
        are reused, and its mapping for the network of ``mapping.hidden``
        units (the same fit).

    Returns
    -------
    MappingComparison

    Examples
    --------
    >>> import lateralline as ll
    >>> sc = ll.load_scenario("joukowski", ["mapping.kind='interpolation'", "field.nx=41", "mapping.compare_hidden=[2]"])   # coarse: seconds
    >>> comp = ll.run_mapping_study(sc)
    >>> print(list(comp.errors))   # the networks of each size and the interpolation baseline
    ['mlp-2', 'interpolation']
    """
    sc = resolve_scenario(sc)
    body, layout, snaps, pod = build_reduced_model(sc, model=model)
    # the model's own network is one of the sizes compared: the same settings give the same fit
    reuse = model is not None and sc.mapping.kind == "mlp" and not sc.mapping.file and model.pod is pod
    c_off, a_off, q_off = off_library_set(sc, pod, body, layout, sc.mapping.test_points, np.random.default_rng(sc.mapping.seed + 1))
    errors, epochs, trained = {}, {}, {}
    sizes = list(sc.mapping.compare_hidden)
    for k, h in enumerate(sizes):
        m = trained[h] = model.mapping if reuse and h == sc.mapping.hidden else build_mapping(sc, pod, snaps, hidden=h, kind="mlp")
        errors[f"mlp-{h}"] = {**m.errors_, "off_library": rmse_report(*m.predict(c_off), a_off, q_off)}
        epochs[f"mlp-{h}"] = int(m.epochs_)
        if progress is not None:
            progress(k + 1, len(sizes) + 1)
    interp = build_mapping(sc, pod, snaps, kind="interpolation")
    c_lib = pod.coefficients_[:, : sc.pod.n_modes]
    split = m.split_  # the same held-out library samples as the networks (the spline passes through them)
    errors["interpolation"] = {
        name: rmse_report(*interp.predict(c_lib[idx]), snaps.alpha[idx], snaps.speed[idx]) for name, idx in split.items() if idx.size
    }
    errors["interpolation"]["off_library"] = rmse_report(*interp.predict(c_off), a_off, q_off)
    if progress is not None:
        progress(len(sizes) + 1, len(sizes) + 1)
    if sc.mapping.kind == "interpolation":
        own = interp
    else:
        own = trained.get(sc.mapping.hidden) or build_mapping(sc, pod, snaps)
    return MappingComparison(
        scenario=sc, formulation=pod.formulation, n_modes=sc.pod.n_modes, hidden=np.array(sizes), errors=errors, epochs=epochs,
        n_off_library=int(sc.mapping.test_points), pod=pod, mapping=own,
    )


