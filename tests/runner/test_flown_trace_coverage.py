"""Coverage of the residual error bars on a flown trace: JSBSim's stock 737 (the shipped
``737-rudder-pulse``), recorded at 40 Hz as a flight-test recorder gives it (white and coloured
sensor noise, biases, gaps, dropped samples), written as a CSV and read back through a mapping file.
The truth is the fit of the same trace without noise. The synthetic counterpart (a two-mode linear
system) is tests/analysis/test_measured_identification.py, whose draws and bands this reuses.

Why this trace and not ``rudder_kick.xml`` (the stock script of tests/runner/test_outside_traces.py):
with this noise its lateral fit stays on the fallback starting pole -1 +- 2j (Dutch roll 2.2360680 rad/s,
zeta 0.4472136, against 1.5803 without noise) with an error bar of 5e-7, unflagged: no coverage can be
read from it.
The 737 pulse's three lateral modes are identified unflagged with and without the noise.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import tomli_w
from scipy import signal

from sortie.analysis.measured_identification import identify_measured_modes
from sortie.runner.record.csv_import import load_column_mapping
from sortie.runner.record.trace_import import read_mapped_trace

SCENARIO = "737-rudder-pulse"  # stock 737, 30 000 ft, 2-s pedal pulse, 120 s logged at 120 Hz
EVERY = 3  # the recorder keeps every third sample: 40 Hz, 4800 samples (a fit takes about 0.1 s)
OUTPUTS = {"beta_deg": "aero/beta-deg", "p_rad_s": "velocities/p-rad_sec", "r_rad_s": "velocities/r-rad_sec",
           "phi_deg": "attitude/phi-deg"}
QUANTITIES = [("dutch roll", "omega_n_rad_s", "omega_n_std_rad_s"), ("dutch roll", "zeta", "zeta_std"),
              ("roll", "time_constant_s", "time_constant_std_s"), ("spiral", "time_constant_s", "time_constant_std_s")]
NOISE, COLOUR, BIAS = 0.02, 0.8, 0.2  # as the synthetic test: fractions of each output's standard deviation
DRAWS, COVERED, RMS_Z = 20, (9, 18), (0.7, 1.5)  # the synthetic test's bands (binomial chance there)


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


def coverage(trace, folder, time_offset=False):
    """Per quantity: draws whose one-standard-error bar holds the truth (the fit of ``trace`` without
    noise), the RMS and mean of error / std, the draws in which it was flagged (no error bar); the
    noise-free and the drawn time offsets, where estimated."""
    clean = identify_measured_modes(trace, "lateral", time_offset=time_offset)
    (truth,) = clean.estimates
    if any(truth.mode(m).flags for m, _, _ in QUANTITIES):  # pytest.fail: not the coverage the xfail expects
        pytest.fail(f"the noise-free fit is flagged: {truth.modes}")
    z, flagged, offsets = [], np.zeros(len(QUANTITIES), int), []
    for seed in range(DRAWS):
        csv, mapping = recorder_csv(trace, seed, folder)
        measured = identify_measured_modes(read_mapped_trace(csv, load_column_mapping(mapping)), "lateral",
                                           time_offset=time_offset)
        (estimate,) = measured.estimates
        offsets += list(measured.time_offsets.values())
        stds = np.array([getattr(estimate.mode(m), s) or np.nan for m, _, s in QUANTITIES])
        flagged += np.isnan(stds)
        z.append([(getattr(estimate.mode(m), q) - getattr(truth.mode(m), q)) for m, q, _ in QUANTITIES] / stds)
    z = np.array(z)
    return (np.abs(z) <= 1.0).sum(axis=0), np.sqrt(np.nanmean(z**2, axis=0)), np.nanmean(z, axis=0), flagged, \
        clean.time_offsets.get("lateral"), offsets


@pytest.mark.jsbsim
@pytest.mark.slow  # 20 CSV round trips and fits: 19-60 s on the loaded two-core machine
@pytest.mark.xfail(strict=True, raises=AssertionError, reason=(
    "measured 2026-12-22: covered 9, 19, 10, 13 of 20 (Dutch roll omega_n, zeta, roll, spiral tau); "
    "RMS(error / std) 1.12, 0.53, 1.34, 0.95; mean error / std +0.88, -0.03, -0.73, +0.50; roll flagged "
    "in 2 draws. The zeta bar is about twice too wide and omega_n and the roll are biased against the "
    "noise-free fit (white noise alone: mean +2.6 and -1.5 std), a bias the same fixed output weights "
    "for truth and draws remove: the estimand moves with the residual weighting: docs/measured-data.md"))
def test_error_bars_cover_the_noise_free_fit_of_a_flown_trace(recorded, tmp_path):
    hits, rms_z, _, flagged, _, _ = coverage(recorded, tmp_path)
    assert not flagged.any(), flagged
    assert np.all((hits >= COVERED[0]) & (hits <= COVERED[1])), hits
    assert np.all((rms_z > RMS_Z[0]) & (rms_z < RMS_Z[1])), rms_z


@pytest.mark.jsbsim
@pytest.mark.slow  # 20 draws of 22 fits each (the offset's grid): about 1-2.5 min on the loaded two-core machine
@pytest.mark.xfail(strict=True, raises=AssertionError, reason=(
    "measured 2026-12-22, outputs 0.035 s late, --time-offset: covered 16, 18, 10, 13 of 20; RMS(error / "
    "std) 0.82, 0.55, 1.17, 0.95 (the zeta bar about twice too wide); roll flagged in 3 draws; the "
    "offset 0.0466 s mean against the noise-free fit's 0.0495 s (0.035 s + the model's own 0.013 s), "
    "scatter 0.0016 s, stated 0.0019 s, 6 of 20 covering it: docs/measured-data.md"))
def test_error_bars_cover_the_noise_free_fit_of_a_flown_trace_with_a_time_skew_estimated(recorded, tmp_path):
    skew_s = 0.035  # 1.4 samples late at 40 Hz, as the synthetic test's 0.07 s at 20 Hz
    hits, rms_z, _, flagged, clean, offsets = coverage(late(recorded, skew_s), tmp_path, time_offset=True)
    found = np.array([o.offset_s for o in offsets])
    # what holds (pytest.fail, not the AssertionError the xfail expects): the noise-free fit finds the
    # skew plus the model's own effective delay (0.013 s), each draw within half a sample
    if abs(clean.offset_s - skew_s - 0.013) > 0.002 or np.any(np.abs(found - clean.offset_s) > 0.5 / 40.0):
        pytest.fail(f"offsets: noise-free {clean.offset_s}, drawn {found}")
    assert not flagged.any(), flagged
    assert np.all((hits >= COVERED[0]) & (hits <= COVERED[1])), hits
    assert np.all((rms_z > RMS_Z[0]) & (rms_z < RMS_Z[1])), rms_z
