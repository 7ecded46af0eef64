"""The run figure: one PNG in the textbook's panel layout, whatever subset of signals was logged."""

from __future__ import annotations

import math
import struct

import matplotlib
import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from sortie.runner.viz.plots import _draw_run, plot_run
from sortie.units import FT

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def full_trace(n: int = 501) -> pd.DataFrame:
    time_s = np.linspace(0.0, 10.0, n)
    wave = np.sin(2.0 * np.pi * 0.3 * time_s)
    return pd.DataFrame(
        {
            "time_s": time_s,
            "fcs/elevator-pos-rad": np.radians(-2.0 + 1.5 * wave),
            "fcs/aileron-pos-deg": 3.0 * wave,
            "fcs/rudder-pos-deg": -1.0 * wave,
            "fcs/throttle-cmd-norm": np.full(n, 0.62),
            "velocities/mach": 0.6 + 0.01 * wave,
            "aero/alpha-deg": 4.0 + wave,
            "velocities/q-rad_sec": 0.05 * wave,
            "flight-path/gamma-deg": 0.5 * wave,
            "velocities/p-rad_sec": 0.1 * wave,
            "velocities/r-rad_sec": -0.02 * wave,
            "aero/beta-deg": 0.2 * wave,
            "attitude/phi-deg": 10.0 * wave,
            "position/h-sl-ft": 20000.0 + 50.0 * wave,
            "position/distance-from-start-lat-mt": 190.0 * time_s,
            "position/distance-from-start-lon-mt": 5.0 * time_s**2,
        }
    )


def png_size(path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def panel_texts(ax) -> list[str]:
    return [text.get_text() for text in ax.texts]


def test_a_full_trace_makes_a_png(tmp_path):
    events = [("doublet start", 1.0), ("doublet end", 3.0)]
    path = plot_run(full_trace(), "F-18 low alpha: elevator doublet", tmp_path / "run.png", events)

    assert path == tmp_path / "run.png"
    assert png_size(path) == (1600, 1200)  # 16 x 12 in at 100 dpi
    assert path.stat().st_size > 50_000  # eleven panels of lines, not a blank page
    assert [p.name for p in tmp_path.iterdir()] == ["run.png"]  # no temporary file left


def test_a_trace_missing_most_signals_still_plots(tmp_path):
    trace = pd.DataFrame({"time_s": [0.0, 0.02, 0.04], "aero/alpha-deg": [4.0, 4.1, 4.3]})
    path = plot_run(trace, "alpha only", tmp_path / "sub" / "run.png")
    width, height = png_size(path)
    assert (width, height) == (1600, 1200)

    axes = _draw_run(Figure(), trace, "alpha only", [])
    assert set(axes) == {"controls", "mach", "alpha", "q", "gamma", "p", "r", "beta", "phi", "altitude", "track"}
    for key, ax in axes.items():
        logged = key == "alpha"
        assert any(text.startswith("not logged") for text in panel_texts(ax)) is not logged, key
        assert len(ax.lines) == int(logged), key


def test_rates_and_radian_angles_are_shown_in_degrees():
    trace = full_trace(11)
    axes = _draw_run(Figure(), trace, "units", [])

    np.testing.assert_allclose(axes["q"].lines[0].get_ydata(), np.degrees(trace["velocities/q-rad_sec"]), rtol=1e-12)
    np.testing.assert_allclose(axes["p"].lines[0].get_ydata(), np.degrees(trace["velocities/p-rad_sec"]), rtol=1e-12)
    np.testing.assert_allclose(axes["r"].lines[0].get_ydata(), np.degrees(trace["velocities/r-rad_sec"]), rtol=1e-12)
    elevator = axes["controls"].lines[0]
    assert elevator.get_label() == "elevator (fcs/elevator-pos-rad)"
    np.testing.assert_allclose(elevator.get_ydata(), -2.0 + 1.5 * np.sin(2 * np.pi * 0.3 * trace["time_s"]), rtol=1e-12)
    np.testing.assert_allclose(axes["alpha"].lines[0].get_ydata(), trace["aero/alpha-deg"])  # already degrees


def test_panels_are_labelled_with_units():
    axes = _draw_run(Figure(), full_trace(11), "labels", [])
    assert axes["q"].get_ylabel() == "q [deg/s]"
    assert axes["altitude"].get_ylabel() == "altitude [ft]"
    assert axes["controls"].get_ylabel() == "surface position [deg]"
    assert all(axes[key].get_xlabel() == "time [s]" for key in axes if key != "track")
    # one unit system: the track in feet beside the altitude in feet
    assert (axes["track"].get_xlabel(), axes["track"].get_ylabel()) == ("east of start [ft]", "north of start [ft]")


def test_events_are_vertical_lines_labelled_once():
    events = [("doublet start", 1.0), ("not a time", math.nan), ("doublet end", 3.0)]
    axes = _draw_run(Figure(), full_trace(11), "events", events)

    for key in ("controls", "mach", "phi", "altitude"):
        vertical = [line for line in axes[key].lines if list(line.get_xdata()) in ([1.0, 1.0], [3.0, 3.0])]
        assert len(vertical) == 2, key
    assert {"doublet start", "doublet end"} <= {text.strip() for text in panel_texts(axes["controls"])}
    assert not any("doublet" in text for text in panel_texts(axes["alpha"]))


def test_ground_track_is_east_against_north():
    trace = full_trace(11)
    axes = _draw_run(Figure(), trace, "track", [])
    track = axes["track"].lines[0]
    np.testing.assert_allclose(track.get_xdata(), trace["position/distance-from-start-lon-mt"] / FT, rtol=1e-12)
    np.testing.assert_allclose(track.get_ydata(), trace["position/distance-from-start-lat-mt"] / FT, rtol=1e-12)


def test_plotting_leaves_pyplot_and_the_backend_alone(tmp_path):
    import matplotlib.pyplot as plt

    backend, figures = matplotlib.get_backend(), plt.get_fignums()
    plot_run(full_trace(11), "no leaks", tmp_path / "run.png")
    assert matplotlib.get_backend() == backend
    assert plt.get_fignums() == figures


def test_a_trace_without_time_is_refused(tmp_path):
    with pytest.raises(ValueError, match="no 'time_s' column"):
        plot_run(pd.DataFrame({"aero/alpha-deg": [1.0]}), "no time", tmp_path / "run.png")
    assert not any(tmp_path.iterdir())


def test_flight_path_angle_is_not_drawn_at_rest():
    trace = full_trace(11)
    trace["velocities/vt-fps"] = np.linspace(0.0, 100.0, 11)  # from rest, as a take-off
    trace["flight-path/gamma-deg"] = np.where(trace["velocities/vt-fps"] < 10.0, 89.0, 1.0)
    axes = _draw_run(Figure(), trace, "take-off", [])
    drawn = axes["gamma"].lines[0].get_ydata()
    assert np.isnan(drawn[0]) and np.all(drawn[1:] == 1.0)  # 0 ft/s hidden; 10 ft/s and on drawn


def test_the_ground_track_is_signed_from_the_direction_of_flight():
    # JSBSim's distances from the start are unsigned: a turn to the west must not be drawn east
    from sortie.runner.viz.plots import signed_ground_track_m

    time_s = np.linspace(0.0, 100.0, 1001)
    psi_deg = np.where(time_s < 50.0, 0.0, 270.0)  # north, then west
    north = np.where(time_s < 50.0, 100.0 * time_s, 5000.0)
    east = np.where(time_s < 50.0, 0.0, -100.0 * (time_s - 50.0))
    trace = pd.DataFrame({"time_s": time_s, "attitude/psi-deg": psi_deg, "velocities/vt-fps": np.full_like(time_s, 328.084),
                          "position/distance-from-start-lat-mt": np.abs(north),
                          "position/distance-from-start-lon-mt": np.abs(east)})
    signed_north, signed_east = signed_ground_track_m(trace, time_s)
    assert np.allclose(signed_north, north) and np.allclose(signed_east, east)


def test_decimation_keeps_every_peak_and_gap():
    from sortie.runner.viz.decimation import MAX_POINTS, envelope_indices

    rng = np.random.default_rng(3)
    bin_size = 750  # samples a bin: the signal is cut into MAX_POINTS // 3 bins of equal size
    values = np.cumsum(rng.normal(size=(MAX_POINTS // 3) * bin_size))
    values[654_321] += 1e3  # a one-sample spike
    values[123_456:123_460] = np.nan  # a gap
    kept = envelope_indices(values)
    assert kept.size <= MAX_POINTS + 2 and np.all(np.diff(kept) > 0)
    assert kept[0] == 0 and kept[-1] == values.size - 1
    assert 654_321 in kept and np.isnan(values[kept]).any()
    # every bin of the kept samples spans what the full line spans there
    for start in range(0, values.size, 40 * bin_size):
        window = slice(start, start + 40 * bin_size)
        inside = kept[(kept >= start) & (kept < start + 40 * bin_size)]
        assert np.nanmax(values[inside]) == np.nanmax(values[window])
        assert np.nanmin(values[inside]) == np.nanmin(values[window])
    np.testing.assert_array_equal(envelope_indices(values[:MAX_POINTS]), np.arange(MAX_POINTS))  # short: whole


def test_a_long_trace_is_drawn_decimated_with_its_extremes(tmp_path):
    trace = full_trace(100_001)
    trace.loc[12_345, "velocities/q-rad_sec"] = 1.0  # a one-sample spike of 57.3 deg/s
    axes = _draw_run(Figure(), trace, "long", [])
    full = {"q": np.degrees(trace["velocities/q-rad_sec"]), "alpha": trace["aero/alpha-deg"], "mach": trace["velocities/mach"]}
    for key in ("q", "alpha", "mach"):
        line = axes[key].lines[0]
        assert len(line.get_ydata()) < 5000, key
        drawn = line.get_ydata()
        assert drawn.max() == full[key].max() and drawn.min() == full[key].min(), key
    assert axes["q"].lines[0].get_ydata().max() == pytest.approx(np.degrees(1.0))
    assert len(axes["track"].lines[0].get_xdata()) < 10_000


def test_the_plot_reads_a_trace_file_column_by_column(tmp_path):
    from sortie.runner.record.trace_writer import TraceColumns, TraceWriter

    trace = full_trace(2001)
    writer = TraceWriter(tmp_path / "run", list(trace.columns))
    for row in trace.to_numpy():
        writer.append(row)
    path = writer.close()
    with TraceColumns(path) as columns:
        from_file = _draw_run(Figure(), columns, "file", [])
    in_memory = _draw_run(Figure(), trace, "memory", [])
    for key in in_memory:
        for drawn, expected in zip(from_file[key].lines, in_memory[key].lines, strict=True):
            np.testing.assert_array_equal(drawn.get_xydata(), expected.get_xydata())


def test_a_long_trace_file_is_plotted_chunk_by_chunk_with_its_peaks_and_signed_track(tmp_path, monkeypatch):
    import sortie.runner.viz.plots as plots
    from sortie.runner.record.trace_writer import TraceWriter
    from sortie.runner.viz.decimation import reduce_chunks

    n = 30_001
    trace = full_trace(n)
    trace["time_s"] = np.linspace(0.0, 100.0, n)
    trace.loc[17_777, "aero/alpha-deg"] = -30.0  # a one-sample dip
    time_s = trace["time_s"].to_numpy()
    trace["attitude/psi-deg"] = np.where(time_s < 50.0, 0.0, 270.0)  # north, then west: east must be signed
    trace["velocities/vt-fps"] = 328.084
    trace["position/distance-from-start-lat-mt"] = np.where(time_s < 50.0, 100.0 * time_s, 5000.0)
    trace["position/distance-from-start-lon-mt"] = np.where(time_s < 50.0, 0.0, 100.0 * (time_s - 50.0))
    writer = TraceWriter(tmp_path / "run", list(trace.columns), rows_per_chunk=1000)
    for row in trace.to_numpy():
        writer.append(row)
    path = writer.close()

    drawn = {}
    monkeypatch.setattr(plots, "REDUCE_ABOVE_ROWS", 10_000)  # this file is "long": read a chunk at a time
    monkeypatch.setattr(plots, "_draw_run", lambda figure, t, *a: drawn.setdefault("axes", _draw_run(figure, t, *a)))
    chunked = []
    monkeypatch.setattr(plots, "reduce_chunks", lambda chunks, rows: chunked.append(1) or reduce_chunks(chunks, rows))
    plots.plot_trace_file(path, "long", tmp_path / "plot.png")

    axes = drawn["axes"]
    assert chunked and (tmp_path / "plot.png").is_file()
    alpha = axes["alpha"].lines[0].get_ydata()
    assert len(alpha) < 5000 and alpha.min() == -30.0 and alpha.max() == trace["aero/alpha-deg"].max()
    north, east = plots.signed_ground_track_m(trace, time_s)  # the whole trace at once
    track = axes["track"].lines[0]
    assert np.isin(track.get_xdata(), east / FT).all() and np.isin(track.get_ydata(), north / FT).all()
    assert track.get_xdata().min() == pytest.approx(-5000.0 / FT, rel=1e-3)  # flown west: drawn west
