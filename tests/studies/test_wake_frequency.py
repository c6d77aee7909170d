"""Study C across wakes: trained on the OpenFOAM run, tested on the Nek5000 DNS.

Independent references: the DNS's own Strouhal number from the FFT peak of its
coefficient a_1 (not the filter's, not the zero-crossing helper), and the DNS's
own coefficients for the phase.
"""

import numpy as np
import pytest


def test_the_frequency_state_tracks_the_confined_dns_and_the_fixed_filter_drifts():
    from lateralline.errors import ModelFileError
    from lateralline.studies.wake import find_nek5000, load_nek5000
    from lateralline.studies.wake_frequency import run_wake_frequency_study

    try:
        find_nek5000()
    except ModelFileError as exc:
        pytest.skip(f"Nek5000 data not available: {exc}")
    data = load_nek5000()
    keep = data["t"] >= 150.0
    a1 = data["a"][keep, 0] - data["a"][keep, 0].mean()
    n = 16 * a1.size
    spec = np.abs(np.fft.rfft(a1 * np.hanning(a1.size), n))
    st_fft = np.fft.rfftfreq(n, 0.1)[np.argmax(spec)]
    st = run_wake_frequency_study(n_probes=(2,), seeds=(0,), coefficient_stds=(0.005,), windows=(("limit cycle", 200.0, 299.9),))
    assert st.reference_strouhal == pytest.approx(st_fft, rel=0.005)
    rows = {r[4]: r for r in st.table()}
    freq, fixed = rows["frequency"], rows["fixed"]
    assert freq[7] == pytest.approx(st_fft, rel=0.01)  # the filter's St against the DNS's FFT
    assert fixed[7] == pytest.approx(st.training_strouhal)  # held at the OpenFOAM run's
    assert st.training_strouhal == pytest.approx(0.1621, abs=0.001)  # the shipped run's metadata value
    assert freq[5] <= 10.0 and freq[6] <= 15.0  # median and 95th percentile |phase error| after two periods
    assert fixed[5] > 3 * freq[5]
    # the figure draws the runs' own series, and names a run it does not have
    import matplotlib

    matplotlib.use("Agg")
    from lateralline.errors import ConfigError
    from lateralline.viz.wake_frequency import plot_wake_frequency

    fig = plot_wake_frequency(st, window="limit cycle", n_probes=2)
    run = next(r for r in st.runs if r.filter == "frequency")
    np.testing.assert_array_equal(fig.axes[1].lines[0].get_ydata(), run.strouhal)
    with pytest.raises(ConfigError, match="no run with window"):
        plot_wake_frequency(st, n_probes=4)
