"""ISO 2631-1 comfort: weightings against Table 3, the digital filter, the metrics."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sims.analysis import comfort

DT = 0.002  # s, 500 Hz

# ISO 2631-1:1997 Table 3, nominal one-third-octave band centres (Hz), weighting factor x 1000.
BAND_CENTRES_HZ = np.array(
    [0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0,
     25.0, 31.5, 40.0, 50.0, 63.0, 80.0]
)  # fmt: skip
TABLE_WK_X1000 = np.array(
    [418, 459, 477, 482, 484, 494, 531, 631, 804, 967, 1039, 1054, 1036, 988, 902, 768, 636, 513,
     405, 314, 246, 186, 132]
)  # fmt: skip
TABLE_WD_X1000 = np.array(
    [853, 944, 992, 1011, 1008, 968, 890, 776, 642, 512, 409, 323, 253, 212, 161, 125, 100, 80,
     63.2, 49.4, 38.8, 29.5, 21.1]
)  # fmt: skip
# The tabulated Wd value at 10 Hz (212) does not follow from Annex A: the formula gives 201.7,
# which is also the geometric mean of its tabulated neighbours (253 at 8 Hz, 161 at 12.5 Hz).
# Every other entry of both tables agrees with Annex A to better than 0.4 %, so 212 is treated
# as a misprint (202) and checked separately below.
WD_SUSPECT_FREQUENCY_HZ = 10.0


def _relative_error(kind: str, table_x1000: np.ndarray) -> np.ndarray:
    return comfort.weighting_magnitude(kind, BAND_CENTRES_HZ) / (table_x1000 / 1000.0) - 1.0


def test_wk_matches_iso_table_at_nominal_band_centres():
    error = _relative_error("Wk", TABLE_WK_X1000)
    assert np.max(np.abs(error)) < 0.03, error
    # Where the weighting is small (above 50 Hz) the comparison in dB is the meaningful one.
    high = BAND_CENTRES_HZ > 50.0
    assert np.all(np.abs(20.0 * np.log10(1.0 + error[high])) < 0.5)


def test_wd_matches_iso_table_at_nominal_band_centres():
    error = _relative_error("Wd", TABLE_WD_X1000)
    regular = BAND_CENTRES_HZ != WD_SUSPECT_FREQUENCY_HZ
    assert np.max(np.abs(error[regular])) < 0.03, error
    high = BAND_CENTRES_HZ > 50.0
    assert np.all(np.abs(20.0 * np.log10(1.0 + error[high])) < 0.5)


def test_wd_at_10_hz_follows_annex_a_and_neighbouring_table_entries():
    magnitude = float(comfort.weighting_magnitude("Wd", WD_SUSPECT_FREQUENCY_HZ))
    neighbours_geometric_mean = np.sqrt(0.253 * 0.161)
    assert magnitude == pytest.approx(0.202, rel=0.005)
    assert magnitude == pytest.approx(neighbours_geometric_mean, rel=0.01)


def test_weighting_magnitude_limits_and_aliases():
    # Wk tends to (f5/f6)^2 = 0.5 on its low-frequency plateau and ~1 around 5-8 Hz.
    assert comfort.weighting_magnitude("z", 1.0) == pytest.approx(
        comfort.weighting_magnitude("Wk", 1.0)
    )
    assert comfort.weighting_magnitude("x", 1.0) == pytest.approx(
        comfort.weighting_magnitude("Wd", 1.0)
    )
    assert comfort.weighting_magnitude("Wk", 0.01) < 1e-3  # 0.4 Hz high-pass
    assert comfort.weighting_magnitude("Wd", 1000.0) < 1e-3  # 100 Hz low-pass
    with pytest.raises(ValueError):
        comfort.weighting_magnitude("Wf", 1.0)


def _sine(frequency_hz: float, amplitude: float, duration_s: float, dt: float = DT) -> np.ndarray:
    t = np.arange(int(round(duration_s / dt))) * dt
    return amplitude * np.sin(2.0 * np.pi * frequency_hz * t)


@pytest.mark.parametrize("kind", ["Wk", "Wd"])
@pytest.mark.parametrize("frequency_hz", [0.5, 1.0, 2.0, 4.0, 8.0, 12.5, 20.0])
def test_digital_sine_gain_matches_analogue_magnitude(kind, frequency_hz):
    settle_s = 8.0  # 0.4 Hz high-pass envelope decays as exp(-1.78 t)
    measure_s = 12.0  # whole number of periods for every tested frequency
    x = _sine(frequency_hz, 1.0, settle_s + measure_s)
    y = comfort.weight_signal(kind, x, DT)
    n_settle = int(round(settle_s / DT))
    gain = np.sqrt(np.mean(y[n_settle:] ** 2)) / np.sqrt(np.mean(x[n_settle:] ** 2))
    expected = float(comfort.weighting_magnitude(kind, frequency_hz))
    assert gain == pytest.approx(expected, rel=0.02)


@pytest.mark.parametrize("kind", ["Wk", "Wd"])
def test_digital_frequency_response_close_to_analogue_up_to_20_hz(kind):
    sos = comfort.weighting_sos(kind, DT)
    f_hz = np.logspace(np.log10(0.1), np.log10(20.0), 200)
    z_inv = np.exp(-2j * np.pi * f_hz * DT)
    response = np.ones_like(z_inv)
    for b0, b1, b2, a0, a1, a2 in sos:
        response *= (b0 + b1 * z_inv + b2 * z_inv**2) / (a0 + a1 * z_inv + a2 * z_inv**2)
    error = np.abs(response) / comfort.weighting_magnitude(kind, f_hz) - 1.0
    assert np.max(np.abs(error)) < 0.01


def test_low_pass_dropped_near_nyquist_and_filter_still_accurate():
    dt_coarse = 1.0 / 200.0  # Nyquist 100 Hz <= f2 / 0.9
    assert comfort.weighting_sos("Wk", dt_coarse).shape == (3, 6)
    assert comfort.weighting_sos("Wk", DT).shape == (4, 6)
    assert comfort.weighting_sos("Wd", DT).shape == (3, 6)
    x = _sine(5.0, 1.0, 20.0, dt=dt_coarse)
    aw = comfort.weighted_rms(x, dt_coarse, "Wk", skip_s=8.0)
    assert aw == pytest.approx(comfort.weighting_magnitude("Wk", 5.0) / np.sqrt(2.0), rel=0.02)


def test_weight_signal_runs_the_compiled_filter():
    """Speed belongs in the benchmark; here only that the compiled filter is the one used."""
    x = np.random.default_rng(1).standard_normal(int(60.0 / DT))
    comfort.weight_signal("Wk", x, DT)
    assert comfort._sosfilt_numba.signatures  # compiled for the call above


def test_numba_and_python_filters_agree():
    x = np.random.default_rng(2).standard_normal(5000)
    sos = comfort.weighting_sos("Wk", DT)
    np.testing.assert_allclose(
        comfort._sosfilt_python(sos, x), comfort.weight_signal("Wk", x, DT), rtol=1e-12, atol=1e-12
    )


@settings(max_examples=20, deadline=None)
@given(
    st.floats(-10.0, 10.0, allow_nan=False),
    st.floats(-10.0, 10.0, allow_nan=False),
    st.integers(0, 2**31 - 1),
)
def test_weighting_is_linear(scale_a, scale_b, seed):
    rng = np.random.default_rng(seed)
    x, y = rng.standard_normal((2, 2000))
    combined = comfort.weight_signal("Wd", scale_a * x + scale_b * y, DT)
    separate = scale_a * comfort.weight_signal("Wd", x, DT) + scale_b * comfort.weight_signal(
        "Wd", y, DT
    )
    np.testing.assert_allclose(combined, separate, atol=1e-9 * (1 + abs(scale_a) + abs(scale_b)))


def test_rms_of_sine_unweighted_and_weighted():
    amplitude = 1.7
    x = _sine(4.0, amplitude, 20.0)
    assert comfort.weighted_rms(x, DT, None) == pytest.approx(amplitude / np.sqrt(2.0), rel=1e-9)
    for kind in ("Wk", "Wd"):
        expected = amplitude * comfort.weighting_magnitude(kind, 4.0) / np.sqrt(2.0)
        assert comfort.weighted_rms(x, DT, kind, skip_s=8.0) == pytest.approx(expected, rel=0.02)


def test_vdv_of_sine():
    amplitude, duration_s, skip_s = 2.0, 20.0, 8.0
    x = _sine(8.0, amplitude, duration_s)
    assert comfort.vdv(x, DT, None) == pytest.approx(
        (3.0 / 8.0 * amplitude**4 * duration_s) ** 0.25, rel=1e-9
    )
    weight = comfort.weighting_magnitude("Wk", 8.0)
    expected = (3.0 / 8.0 * amplitude**4 * (duration_s - skip_s)) ** 0.25 * weight
    assert comfort.vdv(x, DT, "Wk", skip_s=skip_s) == pytest.approx(expected, rel=0.02)


def test_vector_sum_purposes_and_explicit_factors():
    awx, awy, awz = 0.3, 0.4, 0.5
    health = np.sqrt((1.4 * awx) ** 2 + (1.4 * awy) ** 2 + awz**2)
    assert comfort.vector_sum(awx, awy, awz) == pytest.approx(health)
    assert comfort.vector_sum(awx, awy, awz, purpose="comfort") == pytest.approx(
        np.sqrt(awx**2 + awy**2 + awz**2)
    )
    assert comfort.vector_sum(awx, awy, awz, kx=2.0, ky=0.0, kz=1.0) == pytest.approx(
        np.sqrt((2.0 * awx) ** 2 + awz**2)
    )
    assert comfort.axis_factors("health") == (1.4, 1.4, 1.0)
    with pytest.raises(ValueError):
        comfort.vector_sum(awx, awy, awz, purpose="fun")


def test_mtvv_of_burst():
    amplitude = 3.0
    x = np.zeros(int(round(30.0 / DT)))
    burst = _sine(8.0, amplitude, 4.0)
    start = int(round(15.0 / DT))
    x[start : start + burst.size] = burst
    assert comfort.running_rms_max(x, DT, None) == pytest.approx(amplitude / np.sqrt(2.0), rel=1e-3)
    expected = amplitude * comfort.weighting_magnitude("Wk", 8.0) / np.sqrt(2.0)
    mtvv = comfort.running_rms_max(x, DT, "Wk")
    assert mtvv == pytest.approx(expected, rel=0.02)
    assert mtvv > 2.5 * comfort.weighted_rms(x, DT, "Wk")  # the burst dominates the maximum
    with pytest.raises(ValueError):
        comfort.running_rms_max(x[:100], DT, None)


def test_skip_s_drops_the_start():
    quiet = _sine(4.0, 0.5, 10.0)
    loud_start = quiet.copy()
    loud_start[: int(round(2.0 / DT))] *= 20.0
    assert comfort.weighted_rms(loud_start, DT, None, skip_s=2.0) == pytest.approx(
        comfort.weighted_rms(quiet, DT, None, skip_s=2.0), rel=1e-12
    )
    assert comfort.vdv(loud_start, DT, None, skip_s=2.0) < comfort.vdv(loud_start, DT, None)
    with pytest.raises(ValueError):
        comfort.weighted_rms(quiet, DT, None, skip_s=10.0)


def test_seat_comfort_summary_consistent_with_metrics():
    duration_s, skip_s = 20.0, 8.0
    ax = _sine(1.0, 0.8, duration_s)
    ay = _sine(2.0, 0.5, duration_s)
    az = _sine(5.0, 1.2, duration_s)
    az[10] = 50.0  # spike inside the discarded settling period
    summary = comfort.seat_comfort(ax, ay, az, DT, purpose="health", skip_s=skip_s)
    expected_keys = {
        "awx_wd", "awy_wd", "awz_wk", "av_vector_sum", "vdv_x", "vdv_y", "vdv_z", "mtvv_z",
        "crest_x", "crest_y", "crest_z",
        "rms_ax", "peak_ax", "rms_ay", "peak_ay", "rms_az", "peak_az",
    }  # fmt: skip
    assert set(summary) == expected_keys
    assert summary["awz_wk"] == pytest.approx(
        1.2 * comfort.weighting_magnitude("Wk", 5.0) / np.sqrt(2.0), rel=0.02
    )
    assert summary["awx_wd"] == pytest.approx(comfort.weighted_rms(ax, DT, "Wd", skip_s=skip_s))
    assert summary["vdv_y"] == pytest.approx(comfort.vdv(ay, DT, "Wd", skip_s=skip_s))
    assert summary["av_vector_sum"] == pytest.approx(
        comfort.vector_sum(summary["awx_wd"], summary["awy_wd"], summary["awz_wk"])
    )
    assert summary["mtvv_z"] == pytest.approx(summary["awz_wk"], rel=0.01)  # stationary sine
    assert summary["peak_az"] == pytest.approx(1.2, rel=1e-3)  # spike was skipped
    assert summary["rms_ax"] == pytest.approx(0.8 / np.sqrt(2.0), rel=1e-6)
    assert summary["crest_z"] == pytest.approx(np.sqrt(2.0), rel=0.02)
    comfort_summary = comfort.seat_comfort(ax, ay, az, DT, purpose="comfort", skip_s=skip_s)
    assert comfort_summary["av_vector_sum"] < summary["av_vector_sum"]


def test_invalid_inputs_rejected():
    with pytest.raises(ValueError):
        comfort.weight_signal("Wk", np.zeros((2, 10)), DT)
    with pytest.raises(ValueError):
        comfort.weight_signal("Wk", np.array([0.0, np.nan]), DT)
    with pytest.raises(ValueError):
        comfort.weighted_rms(np.zeros(10), -DT, "Wk")
    with pytest.raises(ValueError):
        comfort.seat_comfort(np.zeros(10), np.zeros(10), np.zeros(11), DT)
