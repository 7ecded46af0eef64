"""Modes from measured data: sensor noise (white and coloured), output biases, a time skew, gaps and
uneven time stamps; over seeded noise draws the error bars cover the truth at their stated rate."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import tomli_w
from scipy import signal
from scipy.linalg import block_diag
from scipy.stats import binom

from sortie.analysis.measured_identification import identify_measured_modes, residual_error_bars
from sortie.analysis.time_offset import delay_inputs
from sortie.errors import AnalysisError
from sortie.runner.cli import main
from sortie.runner.cli.status import EXIT_OK

SHORT_PERIOD, PHUGOID = (3.0, 0.4), (0.5, 0.1)  # omega_n [rad/s], zeta: the truth
OUTPUTS = ["aero/alpha-rad", "velocities/q-rad_sec", "attitude/theta-rad", "velocities/vt-fps"]
QUANTITIES = [("short period", "omega_n_rad_s", "omega_n_std_rad_s", SHORT_PERIOD[0]),
              ("short period", "zeta", "zeta_std", SHORT_PERIOD[1]),
              ("phugoid", "omega_n_rad_s", "omega_n_std_rad_s", PHUGOID[0]),
              ("phugoid", "zeta", "zeta_std", PHUGOID[1])]
RATE_HZ, DURATION_S = 20.0, 40.0  # three phugoid periods, 800 samples: a fit takes about a second
NOISE = 0.02  # white and coloured noise, each this fraction of the output's standard deviation
COLOUR = 0.8  # AR(1) coefficient of the coloured part (a 0.22-s correlation time at 20 Hz)
BIAS = 0.2  # output biases: up to this many standard deviations (normal)


def clean_response():
    """A two-mode longitudinal linear system's response to a 1-s elevator pulse with ramps."""
    blocks = [np.array([[-z * w, w * np.sqrt(1 - z * z)], [-w * np.sqrt(1 - z * z), -z * w]])
              for w, z in (SHORT_PERIOD, PHUGOID)]
    rng = np.random.default_rng(1)
    system = (block_diag(*blocks), rng.normal(size=(4, 1)), rng.normal(size=(4, 4)), np.zeros((4, 1)))
    time_s = np.arange(0.0, DURATION_S + 1e-9, 1.0 / RATE_HZ)
    u = 0.02 * np.clip(np.minimum((time_s - 1.0) / 0.1, (2.1 - time_s) / 0.1), 0.0, 1.0)
    _, y, _ = signal.lsim(system, u, time_s, interp=True)
    return time_s, u, y


CLEAN = clean_response()


def measured_trace(seed, skew_s=0.0):
    """The clean response as a flight-test recorder gives it: outputs late by ``skew_s``, white and
    coloured noise, a bias per output, a 3-sample NaN gap per output, 3 samples dropped, time
    stamps printed to 10 ms (even at 20 Hz). The input (the elevator) is measured without noise, as output error assumes."""
    time_s, u, y = CLEAN
    rng = np.random.default_rng(seed)
    trace = pd.DataFrame({"time_s": time_s, "fcs/elevator-pos-rad": u})
    for j, column in enumerate(OUTPUTS):
        scale = np.std(y[:, j])
        coloured = signal.lfilter([np.sqrt(1 - COLOUR**2)], [1, -COLOUR], NOISE * scale * rng.normal(size=len(time_s)))
        values = np.interp(time_s - skew_s, time_s, y[:, j]) + NOISE * scale * rng.normal(size=len(time_s)) + coloured
        values += BIAS * scale * rng.normal()
        gap = int(rng.integers(60, len(time_s) - 60))
        values[gap:gap + 3] = np.nan
        trace[column] = values
    trace["time_s"] = np.round(time_s, 2)
    dropped = rng.choice(np.arange(40, len(time_s) - 10), 3, replace=False)
    return trace.drop(index=dropped).reset_index(drop=True)


def coverage(draws, skew_s, time_offset):
    """Per quantity: how many draws' one-standard-error bars hold the truth, and the RMS of error / std."""
    hits, z = np.zeros(len(QUANTITIES), int), []
    offsets = []
    for seed in range(draws):
        measured = identify_measured_modes(measured_trace(seed, skew_s), "longitudinal", time_offset=time_offset)
        (estimate,) = measured.estimates
        errors = np.array([(getattr(estimate.mode(m), q) - truth) / getattr(estimate.mode(m), s)
                           for m, q, s, truth in QUANTITIES])
        hits += np.abs(errors) <= 1.0
        z.append(errors)
        if time_offset:
            offsets.append(measured.time_offsets["longitudinal"])
    return hits, np.sqrt(np.mean(np.square(z), axis=0)), offsets


# 20 draws at the one-standard-error rate (68.3 %): a count per quantity outside 9..18 has a
# binomial probability of 1.3 % (5 % for one of the four), so a right calibration passes. The
# count alone is a weak test (error bars 1.5x too wide or too narrow still pass 77 % or 73 % of
# the time), so the RMS of error / standard error is held too: with 20 draws it scatters by
# about 16 % (1 / sqrt(2 N)), and 0.7..1.5 is -2..+3 of those.
DRAWS, COVERED, RMS_Z = 20, (9, 18), (0.7, 1.5)


def test_the_binomial_tolerance_is_what_the_comment_says():
    def passing(p):
        return binom.cdf(COVERED[1], DRAWS, p) - binom.cdf(COVERED[0] - 1, DRAWS, p)

    assert 0.98 < passing(0.6827) < 0.99
    # error bars 1.5x too wide cover 86.6 %, 1.5x too narrow 49.5 %: the count still passes 77 % and 73 %
    np.testing.assert_allclose([passing(0.8664), passing(0.4950)], [0.77, 0.73], atol=0.01)


@pytest.mark.slow
def test_error_bars_cover_the_truth_with_noise_biases_gaps_and_uneven_stamps():
    hits, rms_z, _ = coverage(DRAWS, 0.0, time_offset=False)
    # measured: covered 14, 14, 11, 10; RMS(error / std) 1.12, 1.07, 1.29, 1.32 (about 20-30 % narrow:
    # docs/measured-data.md; 13, 13, 11, 9 and 1.12, 1.09, 1.31, 1.34 with the residual weighting)
    assert np.all((hits >= COVERED[0]) & (hits <= COVERED[1])), hits
    assert np.all((rms_z > RMS_Z[0]) & (rms_z < RMS_Z[1])), rms_z


@pytest.mark.slow
def test_error_bars_cover_the_truth_with_a_time_skew_estimated():
    skew_s = 0.07  # 1.4 samples late
    hits, rms_z, offsets = coverage(DRAWS, skew_s, time_offset=True)
    # measured: covered 14, 15, 11, 10; RMS(error / std) 1.09, 0.91, 1.24, 1.33; offsets 0.0739 s mean,
    # 0.006 s scatter, 0.0125 s stated standard error (1.26 and 1.36 with the residual weighting)
    assert np.all((hits >= COVERED[0]) & (hits <= COVERED[1])), hits
    assert np.all((rms_z > RMS_Z[0]) & (rms_z < RMS_Z[1])), rms_z
    found = np.array([o.offset_s for o in offsets])
    # the offset is found to within a sample, and on average to within its stated error
    assert np.all(np.abs(found - skew_s) < 1.0 / RATE_HZ), found
    assert abs(np.mean(found) - skew_s) < np.mean([o.std_s for o in offsets])


def test_an_unestimated_skew_biases_the_modes_and_the_estimated_one_removes_it():
    time_s, u, y = CLEAN
    trace = pd.DataFrame({"time_s": time_s, "fcs/elevator-pos-rad": u})
    for j, column in enumerate(OUTPUTS):  # noise-free, outputs 0.15 s (three samples) late
        trace[column] = np.interp(time_s - 0.15, time_s, y[:, j])
    (plain,) = identify_measured_modes(trace, "longitudinal").estimates
    measured = identify_measured_modes(trace, "longitudinal", time_offset=True)
    (fitted,) = measured.estimates
    # measured: unestimated, the short period's zeta -1.2 % and omega_n +2.0 % (with the residual weighting
    # +4.7 % and -1.3 %); estimated, both within 1e-5
    assert abs(plain.mode("short period").zeta / SHORT_PERIOD[1] - 1) > 0.008
    assert abs(plain.mode("short period").omega_n_rad_s / SHORT_PERIOD[0] - 1) > 0.015
    np.testing.assert_allclose([fitted.mode("short period").omega_n_rad_s, fitted.mode("short period").zeta,
                                fitted.mode("phugoid").omega_n_rad_s, fitted.mode("phugoid").zeta],
                               [*SHORT_PERIOD, *PHUGOID], rtol=1e-4)
    assert measured.time_offsets["longitudinal"].offset_s == pytest.approx(0.15, abs=1e-3)  # measured: 0.15009
    assert measured.time_offsets["longitudinal"].evaluations == 12  # 11 grid points over +-0.25 s, then the vertex
    assert any(d.startswith("time offset") for d in fitted.diagnostics)


def test_sortie_modes_reads_a_flight_test_csv_and_finds_its_time_skew(tmp_path, capsys):
    """The CLI path: a CSV in flight-test units (degrees, knots) through a mapping file, outputs 0.15 s late."""
    trace = measured_trace(2, skew_s=0.15)
    table = pd.DataFrame({"t_ms": 1000 * trace["time_s"], "de_deg": np.degrees(trace["fcs/elevator-pos-rad"]),
                          "aoa_deg": np.degrees(trace["aero/alpha-rad"]), "q_rad_s": trace["velocities/q-rad_sec"],
                          "theta_deg": np.degrees(trace["attitude/theta-rad"]),
                          "tas_kts": trace["velocities/vt-fps"] * 0.3048 / 0.514444})
    table.to_csv(tmp_path / "flight.csv", index=False, na_rep="")
    (tmp_path / "map.toml").write_text(tomli_w.dumps({"time_column": "t_ms", "time_convert": "ms->s", "columns": {
        "de_deg": "fcs/elevator-pos-deg", "aoa_deg": "aero/alpha-deg", "q_rad_s": "velocities/q-rad_sec",
        "theta_deg": "attitude/theta-deg", "tas_kts": {"signal": "velocities/vt-fps", "convert": "kts->fps"}}}))
    assert main(["modes", str(tmp_path / "flight.csv"), "--mapping", str(tmp_path / "map.toml"), "--time-offset",
                 "--out", str(tmp_path / "out"), "--json"]) == EXIT_OK
    result = json.loads(capsys.readouterr().out)
    (estimate,) = result["estimates"]
    (note,) = [d for d in estimate["diagnostics"] if d.startswith("time offset")]
    offset_s, std_s = float(note.split(": ")[1].split(" ")[0]), float(note.split("± ")[1].split(" ")[0])
    assert abs(offset_s - 0.15) < 3 * std_s + 0.01, note
    for name, quantity, std, truth in QUANTITIES:
        mode = next(m for m in estimate["modes"] if m["name"] == name)
        assert abs(mode[quantity] - truth) < 4 * mode[std], (name, quantity)
    assert any("gaps bridged" in n for n in result["notes"]) and any("resampled" in n for n in result["notes"])
    assert json.loads((tmp_path / "out" / "modes.json").read_text())["estimates"][0]["modes"] == estimate["modes"]


def test_delaying_the_inputs_moves_only_the_fcs_columns():
    trace = measured_trace(0).dropna()
    shifted = delay_inputs(trace, 0.1)
    pd.testing.assert_series_equal(shifted["aero/alpha-rad"], trace["aero/alpha-rad"])
    t = trace["time_s"].to_numpy()
    np.testing.assert_allclose(shifted["fcs/elevator-pos-rad"], np.interp(t - 0.1, t, trace["fcs/elevator-pos-rad"]))


def test_residual_error_bars_drop_only_the_structure_part():
    (estimate,) = identify_measured_modes(measured_trace(3), "longitudinal", error_bars="with-structure").estimates
    mode = estimate.mode("short period")
    reduced = residual_error_bars(estimate).mode("short period")
    np.testing.assert_allclose(reduced.zeta_std**2, mode.zeta_std**2 - mode.structure_std["zeta"] ** 2, rtol=1e-9)
    assert reduced.omega_n_rad_s == mode.omega_n_rad_s


@pytest.mark.parametrize("kwargs, message", [
    ({"error_bars": "none"}, "error_bars 'none'; expected one of residual, with-structure"),
    ({"weighting": "none"}, "weighting 'none'; expected one of residual, signal"),
    ({"time_offset": True, "max_offset_s": 0.0}, "max_offset_s 0.0; expected a positive time"),
    ({"time_offset": True, "max_offset_s": 0.02}, "expected at least the sample step"),
    ({"time_offset": True, "max_offset_s": 0.1}, r"at the edge of the 0.1 s searched \(\+0.1 s\)"),
], ids=["error-bars", "weighting", "offset-not-positive", "offset-below-a-step", "offset-outside"])
def test_bad_options_are_clear_errors(kwargs, message):
    with pytest.raises(AnalysisError, match=message):
        identify_measured_modes(measured_trace(0, skew_s=0.15), "longitudinal", **kwargs)
