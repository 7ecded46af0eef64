"""Coverage of the residual error bars on a flown trace: JSBSim's stock 737 (the shipped
``737-rudder-pulse``), recorded at 40 Hz as a flight-test recorder gives it (white and coloured
sensor noise, biases, gaps, dropped samples), written as a CSV and read back through a mapping file.
The truth is the fit of the same trace without noise (the estimand of the fit, model-structure error
included: the bars cover the noise, not the structure error). Measured data are fitted with output
weights fixed by the data (``weighting="signal"``), so that estimand does not move with the noise. The synthetic counterpart (a two-mode
linear system) is tests/analysis/test_measured_identification.py, whose draws and bands this reuses.
The seeds (100-119) were fixed before these tests were first run with them; seeds 0-19 happen to give
a Dutch roll scatter 0.6 of its 400-draw value (docs/measured-data.md).

The stock script of tests/runner/test_outside_traces.py, ``rudder_kick.xml`` (20 s), is covered too,
for its Dutch roll (the last test): its fit once stalled on the fallback start -1 +- 2j with bars of
5e-7, the projection's rank flipping on the exactly dependent columns of its two like-shaped inputs.
The 737 pulse's three lateral modes are identified unflagged with and without the noise.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import tomli_w
from scipy import signal

from sortie.analysis.measured_identification import identify_measured_modes
from sortie.runner.flight.fdm import JSBSIM_ROOT
from sortie.runner.flight.runscript import load_script_info
from sortie.runner.record.csv_import import load_column_mapping
from sortie.runner.record.trace_import import read_mapped_trace
from sortie.runner.run import run_script

SCENARIO = "737-rudder-pulse"  # stock 737, 30 000 ft, 2-s pedal pulse, 120 s logged at 120 Hz
EVERY = 3  # the recorder keeps every third sample: 40 Hz, 4800 samples (a fit takes about 0.1 s)
OUTPUTS = {"beta_deg": "aero/beta-deg", "p_rad_s": "velocities/p-rad_sec", "r_rad_s": "velocities/r-rad_sec",
           "phi_deg": "attitude/phi-deg"}
QUANTITIES = [("dutch roll", "omega_n_rad_s", "omega_n_std_rad_s"), ("dutch roll", "zeta", "zeta_std"),
              ("roll", "time_constant_s", "time_constant_std_s"), ("spiral", "time_constant_s", "time_constant_std_s")]
NOISE, COLOUR, BIAS = 0.02, 0.8, 0.2  # as the synthetic test: fractions of each output's standard deviation
SEEDS = range(100, 120)
# the synthetic test's bands (binomial chance there), the count as a fraction of the draws with a bar
# (9-18 of 20); the mean error / std within 3 of its sampling errors (1 / sqrt(20)): the fit's estimand
# moving with the noise level (the residual weighting: a mean of +0.9 for omega_n) fails it
COVERED, RMS_Z, MEAN_Z = (0.45, 0.90), (0.7, 1.5), 3 / np.sqrt(len(SEEDS))
# the roll mode is flagged "depends on the outputs" (no error bar) in some draws: 16 of 100 at 2 %
# noise (without p its lambda moves 5 %); the other modes never
MAY_BE_FLAGGED = {"roll"}


@pytest.fixture(scope="module")
def recorded(flown_scenario):
    """The flight at 40 Hz: ``time_s``, the ``fcs/`` columns (inputs, noise-free) and the lateral outputs."""
    trace = flown_scenario(SCENARIO).trace.iloc[::EVERY].reset_index(drop=True)
    return trace[["time_s", *[c for c in trace.columns if c.startswith("fcs/")], *OUTPUTS.values()]]


def late(trace, skew_s):
    """``trace`` with its outputs ``skew_s`` late (interpolated), the inputs on time."""
    time_s, moved = trace["time_s"].to_numpy(), trace.copy()
    for column in OUTPUTS.values():
        moved[column] = np.interp(time_s - skew_s, time_s, trace[column])
    return moved


def recorder_csv(trace, seed, folder):
    """``trace`` as a recorder writes it (each output: white and AR(1) noise, a bias, a 3-sample NaN gap;
    3 rows dropped; time in ms), and its mapping file; the outputs under flight-test names."""
    rng = np.random.default_rng(seed)
    time_s = trace["time_s"].to_numpy()
    table = pd.DataFrame({"t_ms": np.round(1000 * time_s, 1)})
    for column in trace.columns[1:]:
        table[column] = trace[column].to_numpy()
    for name, signal_name in OUTPUTS.items():
        values = table.pop(signal_name).to_numpy()
        scale = np.std(values)
        coloured = signal.lfilter([np.sqrt(1 - COLOUR**2)], [1, -COLOUR], NOISE * scale * rng.normal(size=len(time_s)))
        values = values + NOISE * scale * rng.normal(size=len(time_s)) + coloured + BIAS * scale * rng.normal()
        gap = int(rng.integers(60, len(time_s) - 60))
        values[gap:gap + 3] = np.nan
        table[name] = values
    dropped = rng.choice(np.arange(40, len(time_s) - 10), 3, replace=False)
    table.drop(index=dropped).to_csv(folder / f"flight-{seed}.csv", index=False, na_rep="")
    columns = {c: c for c in trace.columns[1:] if c not in OUTPUTS.values()} | OUTPUTS
    (folder / "map.toml").write_text(tomli_w.dumps({"time_column": "t_ms", "time_convert": "ms->s",
                                                     "columns": columns}))
    return folder / f"flight-{seed}.csv", folder / "map.toml"


def coverage(trace, folder, time_offset=False, max_offset_s=0.1):
    """Per quantity: draws whose one-standard-error bar holds the truth (the fit of ``trace`` without
    noise), the RMS and mean of error / std, the draws in which it was flagged (no error bar); the
    noise-free and the drawn time offsets, where estimated (searched over +-``max_offset_s``: 0.1 s
    holds the 0.05 s found in 9 grid points, against 21 for the default 0.25 s). The count and the RMS
    are over the draws with a bar."""
    clean = identify_measured_modes(trace, "lateral", time_offset=time_offset, max_offset_s=max_offset_s)
    (truth,) = clean.estimates
    if any(truth.mode(m).flags for m, _, _ in QUANTITIES):  # pytest.fail: not the coverage the xfail expects
        pytest.fail(f"the noise-free fit is flagged: {truth.modes}")
    z, flagged, offsets = [], np.zeros(len(QUANTITIES), int), []
    for seed in SEEDS:
        csv, mapping = recorder_csv(trace, seed, folder)
        measured = identify_measured_modes(read_mapped_trace(csv, load_column_mapping(mapping)), "lateral",
                                           time_offset=time_offset, max_offset_s=max_offset_s)
        (estimate,) = measured.estimates
        offsets += list(measured.time_offsets.values())
        stds = np.array([getattr(estimate.mode(m), s) or np.nan for m, _, s in QUANTITIES])
        flagged += np.isnan(stds)
        z.append([(getattr(estimate.mode(m), q) - getattr(truth.mode(m), q)) for m, q, _ in QUANTITIES] / stds)
    z = np.array(z)
    with_bar = len(SEEDS) - flagged
    return (np.abs(z) <= 1.0).sum(axis=0) / with_bar, np.sqrt(np.nanmean(z**2, axis=0)), np.nanmean(z, axis=0), \
        flagged, clean.time_offsets.get("lateral"), offsets


def assert_covered(hits, rms_z, mean_z, flagged):
    """The bands, and only the roll may lose its bar (in fewer than half the draws)."""
    may = np.array([m in MAY_BE_FLAGGED for m, _, _ in QUANTITIES])
    assert not flagged[~may].any() and np.all(flagged < len(SEEDS) / 2), flagged
    assert np.all((hits >= COVERED[0]) & (hits <= COVERED[1])), hits
    assert np.all((rms_z > RMS_Z[0]) & (rms_z < RMS_Z[1])), rms_z
    assert np.all(np.abs(mean_z) < MEAN_Z), mean_z


@pytest.mark.jsbsim
@pytest.mark.slow  # 20 CSV round trips and fits: 19-60 s on the loaded two-core machine
def test_error_bars_cover_the_noise_free_fit_of_a_flown_trace(recorded, tmp_path):
    hits, rms_z, mean_z, flagged, _, _ = coverage(recorded, tmp_path)
    assert_covered(hits, rms_z, mean_z, flagged)


@pytest.mark.jsbsim
@pytest.mark.slow  # 20 draws of 10 fits each (the offset's grid and its vertex)
def test_error_bars_cover_the_noise_free_fit_of_a_flown_trace_with_a_time_skew_estimated(recorded, tmp_path):
    skew_s = 0.035  # 1.4 samples late at 40 Hz, as the synthetic test's 0.07 s at 20 Hz
    hits, rms_z, mean_z, flagged, clean, offsets = coverage(late(recorded, skew_s), tmp_path, time_offset=True)
    found = np.array([o.offset_s for o in offsets])
    # the noise-free fit finds the skew plus the model's own effective delay (0.013 s), each draw within
    # half a sample, and the offset's bars cover the noise-free offset as the modes' do
    assert abs(clean.offset_s - skew_s - 0.013) < 0.002, clean.offset_s
    assert np.all(np.abs(found - clean.offset_s) < 0.5 / 40.0), found
    offset_z = (found - clean.offset_s) / np.array([o.std_s for o in offsets])
    assert COVERED[0] <= np.mean(np.abs(offset_z) <= 1) <= COVERED[1], offset_z
    assert_covered(hits, rms_z, mean_z, flagged)


@pytest.mark.jsbsim
def test_the_fits_estimand_does_not_move_with_the_noise_level(recorded):
    """The trace with 0.2 % white noise (no gaps: their interpolation is a model error of its own at
    this noise level) against the noise-free fit: weights fixed by the data ("signal", the measured
    default) find the same Dutch roll and roll; weights from the residual of the pass before move
    them by many standard errors, since the 737's structure error then weights the clean fit."""
    rng = np.random.default_rng(7)
    noisy = recorded.copy()
    for column in OUTPUTS.values():
        noisy[column] += 0.002 * np.std(recorded[column]) * rng.normal(size=len(recorded))
    z = {}
    for weighting in ("signal", "residual"):
        (truth,) = identify_measured_modes(recorded, "lateral", weighting=weighting).estimates
        (estimate,) = identify_measured_modes(noisy, "lateral", weighting=weighting).estimates
        z[weighting] = [(getattr(estimate.mode(m), q) - getattr(truth.mode(m), q)) / getattr(estimate.mode(m), s)
                        for m, q, s in (QUANTITIES[0], QUANTITIES[2])]
    # measured (seeds 0-9 of the same recipe): signal mean +0.0 and -0.1 std, residual +11.6 and -9.6
    assert np.all(np.abs(z["signal"]) < 3), z
    assert np.all(np.abs(z["residual"]) > 5), z


@pytest.mark.jsbsim
@pytest.mark.parametrize("rate_hz", [10, 13, 20])
def test_a_noise_free_history_logged_slowly_gives_its_modes_or_flags_them(flown_scenario, rate_hz):
    """The shipped c172p elevator pulse, without noise, kept at 10, 13 and 20 Hz, fitted as measured
    data: every mode that keeps its bar is the one the 120-Hz log gives (within 5 % / 10 %). Seen
    before the checks: at 10 Hz a short period of 120.46 rad/s (its alias), unflagged; at 13 Hz the
    short-period and phugoid names swapped."""
    trace = flown_scenario("c172p-elevator-pulse").trace
    (full,) = identify_measured_modes(trace, "longitudinal").estimates
    every = int(round(1.0 / (rate_hz * float(trace["time_s"].diff().median()))))
    (slow,) = identify_measured_modes(trace.iloc[::every].reset_index(drop=True), "longitudinal").estimates
    for mode in full.modes:
        fitted = slow.mode(mode.name)
        if not fitted.flags:
            assert fitted.omega_n_rad_s == pytest.approx(mode.omega_n_rad_s, rel=0.05), (rate_hz, fitted)
            assert fitted.zeta == pytest.approx(mode.zeta, rel=0.10), (rate_hz, fitted)


SCRIPT = JSBSIM_ROOT / "scripts" / "rudder_kick.xml"  # the stock 737 script of tests/runner/test_outside_traces.py
SCRIPT_SEEDS = range(300, 320)  # fixed before the first run with them (seeds 100 and 118 were looked at: the fix)


@pytest.fixture(scope="module")
def kicked(tmp_path_factory):
    """``rudder_kick.xml`` flown by sortie at 40 Hz (20 s: rudder and aileron ramps held to the end)."""
    dt_s = load_script_info(SCRIPT).dt_s
    trace = run_script(SCRIPT, tmp_path_factory.mktemp("kick"), log_rate_hz=1.0 / (3 * dt_s)).trace
    return trace[["time_s", *[c for c in trace.columns if c.startswith("fcs/")], *OUTPUTS.values()]]


@pytest.mark.jsbsim
def test_error_bars_cover_the_dutch_roll_of_the_stock_script_with_sensor_noise(kicked, tmp_path):
    """Issue 31 3(b) on the trace of 3(a) itself, with the recipe above. Its aileron and rudder commands
    have one shape, so the fit's basis has exactly dependent columns; until they were dropped by SVD
    (analysis/identification.py, _project_dependent) the residual jumped with the poles, the fit stalled
    on its fallback Dutch roll -1 +- 2j and the roll came out 1.31 s against 0.77 s with a 2e-6-s bar.
    20 s do not determine the roll and spiral: flagged, or within three of their bars."""
    (truth,) = identify_measured_modes(kicked, "lateral").estimates
    dutch_roll = truth.mode("dutch roll")
    assert not dutch_roll.flags, dutch_roll.flags
    z = []
    for seed in SCRIPT_SEEDS:
        csv, mapping = recorder_csv(kicked, seed, tmp_path)
        (estimate,) = identify_measured_modes(read_mapped_trace(csv, load_column_mapping(mapping)), "lateral").estimates
        fitted = estimate.mode("dutch roll")
        assert not fitted.flags, (seed, fitted.flags)
        z.append([(fitted.omega_n_rad_s - dutch_roll.omega_n_rad_s) / fitted.omega_n_std_rad_s,
                  (fitted.zeta - dutch_roll.zeta) / fitted.zeta_std])
        for name, quantity, std in QUANTITIES[2:]:
            mode = estimate.mode(name)
            assert mode.flags or abs(getattr(mode, quantity) - getattr(truth.mode(name), quantity)) <= 3 * getattr(
                mode, std), (seed, mode)
    z = np.array(z)
    covered, rms_z, mean_z = np.mean(np.abs(z) <= 1, axis=0), np.sqrt(np.mean(z**2, axis=0)), np.mean(z, axis=0)
    assert np.all((covered >= COVERED[0]) & (covered <= COVERED[1])), covered
    assert np.all((rms_z > RMS_Z[0]) & (rms_z < RMS_Z[1])), rms_z
    assert np.all(np.abs(mean_z) < MEAN_Z), mean_z
