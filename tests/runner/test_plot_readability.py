"""The run plot read at a glance (issue 31, item 4): checked on the figure's objects, not its pixels.

Labels and legends clear of the data and of each other, no second axis for a constant throttle,
the input's neighbourhood zoomed, a least span per unit (noise drawn flat, "no lateral motion"
said), a ground track whose limits hug it, in the altitude's unit.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from sortie.analysis.figures import new_figure
from sortie.runner.viz.plots import (
    MIN_SPAN,
    TRACK_MIN_SPAN_FRACTION,
    ZOOM_MAX_FRACTION,
    ZOOM_MIN_S,
    _draw_run,
    input_window_s,
)
from sortie.units import FT

LATERAL_PANELS = ("p", "r", "beta", "phi")


def pulse_trace(start_s: float = 1.0, length_s: float = 2.0, duration_s: float = 200.0, rate_hz: float = 40.0,
                lateral_noise: float = 1e-3, throttle=0.64) -> pd.DataFrame:
    """A level flight north with an elevator pulse, a short period after it, lateral noise."""
    time_s = np.arange(0.0, duration_s + 0.5 / rate_hz, 1.0 / rate_hz)
    rng = np.random.default_rng(7)
    after = np.clip(time_s - start_s, 0.0, None)
    short_period = np.where(time_s > start_s, np.exp(-0.8 * after) * np.sin(2.5 * after), 0.0)
    noise = {name: lateral_noise * rng.standard_normal(time_s.size) for name in LATERAL_PANELS}
    return pd.DataFrame({
        "time_s": time_s,
        "fcs/elevator-pos-deg": np.where((time_s >= start_s) & (time_s < start_s + length_s), -8.0, -10.0),
        "fcs/aileron-pos-deg": np.zeros_like(time_s),
        "fcs/rudder-pos-deg": np.zeros_like(time_s),
        "fcs/throttle-cmd-norm": np.broadcast_to(throttle, time_s.shape) if np.isscalar(throttle) else throttle,
        "velocities/mach": 0.3 + 0.02 * np.sin(0.1 * time_s),
        "aero/alpha-deg": 2.0 + 3.0 * short_period,
        "velocities/q-deg_sec": 6.0 * short_period,
        "flight-path/gamma-deg": 5.0 * np.sin(0.1 * time_s),
        "velocities/p-deg_sec": noise["p"], "velocities/r-deg_sec": noise["r"],
        "aero/beta-deg": noise["beta"], "attitude/phi-deg": noise["phi"],
        "position/h-sl-ft": 5000.0 - 400.0 * np.sin(0.1 * time_s),
        "position/distance-from-start-lat-mt": 100.0 * time_s,  # 20 km straight north
        "position/distance-from-start-lon-mt": np.zeros_like(time_s),
    })


def drawn(trace, events=()):
    """The figure drawn (its text and legends placed) and its axes by panel."""
    figure = new_figure((16.0, 12.0), layout=None)
    axes = _draw_run(figure, trace, "readability", list(events))
    figure.draw_without_rendering()
    return figure, axes


def overlaps(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_event_labels_stay_inside_the_controls_panel():
    # "trim" at t = 0 used to stand left of the panel, over the 0 tick; one at the end right of it
    figure, axes = drawn(pulse_trace(), [("trim", 0.0), ("gust", 50.0), ("end", 200.0)])
    controls = axes["controls"]
    frame = controls.get_window_extent()
    labels = {text.get_text(): text.get_window_extent() for text in controls.texts}
    assert set(labels) == {"trim", "gust", "end"}
    for name, box in labels.items():
        assert frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1, name
    tick_labels = [tick.get_window_extent() for tick in controls.get_yticklabels() if tick.get_text()]
    assert tick_labels and not any(overlaps(labels["trim"], tick) for tick in tick_labels)


def test_events_at_one_instant_share_one_label():
    _, axes = drawn(pulse_trace(), [("pickle", 5.0), ("release: mk82", 5.0), ("impact", 100.0)])
    assert sorted(text.get_text() for text in axes["controls"].texts) == ["impact", "pickle, release: mk82"]
    track_labels = [text.get_text() for text in axes["track"].texts]
    assert "pickle, release: mk82" in track_labels


@pytest.mark.parametrize("every_control_moves", [False, True], ids=["elevator pulse", "every control and the throttle"])
def test_legends_stand_outside_every_panel(every_control_moves):
    trace = pulse_trace()
    if every_control_moves:  # the most legend entries: three surfaces, the throttle, three rates
        pulse = trace["fcs/elevator-pos-deg"] + 10.0
        trace["fcs/aileron-pos-deg"], trace["fcs/rudder-pos-deg"] = 0.5 * pulse, -pulse
        trace["fcs/throttle-cmd-norm"] = 0.6 + 0.01 * pulse
    figure, axes = drawn(trace)
    legends = [ax.get_legend() for ax in (axes["controls"], axes["zoom"])]
    assert all(legend is not None for legend in legends)
    frames = [ax.get_window_extent() for ax in figure.axes]
    for legend in legends:
        box = legend.get_window_extent()
        assert not any(overlaps(box, frame) for frame in frames), legend
        assert box.y1 <= figure.bbox.y1 and box.x1 <= figure.bbox.x1  # on the page
    # nor over a panel's title or each other
    assert not overlaps(legends[0].get_window_extent(), legends[1].get_window_extent())
    title = axes["controls"]._left_title  # the panel's title, moved left for the legend (matplotlib has no public getter)
    assert title.get_text() == "control inputs"
    assert not overlaps(legends[0].get_window_extent(), title.get_window_extent())


def test_a_constant_throttle_gets_a_legend_entry_not_an_axis():
    _, axes = drawn(pulse_trace(throttle=0.64))
    assert "throttle" not in axes
    assert not [ax for ax in axes["controls"].figure.axes if ax.get_ylabel() == "throttle command [-]"]
    labels = [text.get_text() for text in axes["controls"].get_legend().get_texts()]
    assert "throttle (fcs/throttle-cmd-norm, held at 0.64)" in labels
    assert "aileron (fcs/aileron-pos-deg, held at 0)" in labels

    time_s = pulse_trace()["time_s"].to_numpy()
    moving = np.where(time_s < 50.0, 0.3, 0.0)  # throttle to idle at 50 s
    _, axes = drawn(pulse_trace(throttle=moving))
    assert axes["throttle"].get_ylabel() == "throttle command [-]"
    np.testing.assert_array_equal(axes["throttle"].lines[0].get_ydata()[[0, -1]], [0.3, 0.0])


def test_a_short_input_is_zoomed_with_its_response_at_full_resolution():
    trace = pulse_trace(start_s=1.0, length_s=2.0)
    _, axes = drawn(trace)
    low, high = axes["zoom"].get_xlim()
    assert low <= 1.0 and high >= 3.0 + 2.0  # the pulse and what follows it
    assert ZOOM_MIN_S - 0.1 <= high - low <= ZOOM_MAX_FRACTION * 200.0
    rates = axes["zoom rates"]
    q = next(line for line in rates.lines if line.get_label() == "q")
    inside = (trace["time_s"] >= low) & (trace["time_s"] <= high)
    np.testing.assert_array_equal(q.get_xdata(), trace["time_s"][inside])  # every sample of the window
    np.testing.assert_array_equal(q.get_ydata(), trace["velocities/q-deg_sec"][inside])
    assert [line.get_label() for line in axes["zoom"].lines if line.get_label() in ("elevator", "aileron")] == ["elevator"]


@pytest.mark.parametrize("seed", range(6))
def test_the_zoom_window_holds_any_short_input(seed):
    # random pulses and run lengths, none of them the cases the window was built on
    rng = np.random.default_rng(seed)
    duration_s = rng.uniform(60.0, 600.0)
    length_s = rng.uniform(0.2, 0.05 * duration_s)
    start_s = rng.uniform(0.0, duration_s - 10.0 * length_s - ZOOM_MIN_S)
    low, high = input_window_s(pulse_trace(start_s, length_s, duration_s, rate_hz=20.0))
    assert low <= start_s and high >= start_s + length_s
    assert high - low <= ZOOM_MAX_FRACTION * duration_s
    assert high - low >= min(ZOOM_MIN_S, duration_s - low) - 0.1


def test_no_zoom_when_the_controls_move_over_much_of_the_run():
    assert input_window_s(pulse_trace(start_s=10.0, length_s=100.0)) is None
    flat = pulse_trace()
    flat["fcs/elevator-pos-deg"] = -10.0
    assert input_window_s(flat) is None
    _, axes = drawn(flat)
    assert "zoom" not in axes


def test_noise_is_drawn_flat_and_called_no_lateral_motion():
    _, axes = drawn(pulse_trace(lateral_noise=1e-3))
    for key, unit in zip(LATERAL_PANELS, ("deg_sec", "deg_sec", "deg", "deg"), strict=True):
        low, high = axes[key].get_ylim()
        assert high - low >= MIN_SPAN[unit], key
        assert any(text.get_text().startswith("no lateral motion") for text in axes[key].texts), key
    low, high = axes["q"].get_ylim()  # a real motion keeps its own scale
    assert high - low > MIN_SPAN["deg_sec"]
    assert not any("no lateral motion" in text.get_text() for text in axes["q"].texts)


def test_real_lateral_motion_is_not_called_quiet():
    trace = pulse_trace(lateral_noise=1e-3)
    trace["velocities/p-deg_sec"] = 2.0 * np.sin(trace["time_s"])
    _, axes = drawn(trace)
    assert axes["p"].get_ylim()[1] - axes["p"].get_ylim()[0] == pytest.approx(4.0, rel=0.15)
    assert not any("no lateral motion" in text.get_text() for key in LATERAL_PANELS for text in axes[key].texts)
    low, high = axes["r"].get_ylim()  # a quiet panel beside it is still drawn at the least span
    assert high - low >= MIN_SPAN["deg_sec"]


def test_a_straight_track_gets_limits_around_it_in_feet():
    _, axes = drawn(pulse_trace())  # 20 km north: once drawn on an east axis of +-30 km
    track = axes["track"]
    north_ft = 20_000.0 / FT
    low, high = track.get_ylim()
    assert low < 0.0 < north_ft < high and high - low < 1.2 * north_ft
    low, high = track.get_xlim()
    assert high - low == pytest.approx(1.1 * TRACK_MIN_SPAN_FRACTION * north_ft, rel=0.01)
    assert "scales differ" in track.get_title()
    assert axes["altitude"].get_ylabel().endswith("[ft]") and track.get_xlabel().endswith("[ft]")
    assert track.get_ylabel().endswith("[ft]")


def test_a_turning_track_keeps_equal_scales():
    trace = pulse_trace()
    angle = trace["time_s"].to_numpy() / 200.0 * np.pi / 2  # a quarter circle of 10 km radius
    trace["position/distance-from-start-lat-mt"] = 1e4 * np.sin(angle)
    trace["position/distance-from-start-lon-mt"] = 1e4 * (1.0 - np.cos(angle))
    _, axes = drawn(trace)
    track = axes["track"]
    assert track.get_aspect() == 1.0 and track.get_adjustable() == "box"
    for low, high in (track.get_xlim(), track.get_ylim()):
        assert high - low == pytest.approx(1.1e4 / FT, rel=0.01)  # the data and a 5 % margin each side
    assert track.get_title() == "ground track"


@pytest.mark.jsbsim
def test_the_readme_first_scenario_reads_at_a_glance(flown_scenario):
    # the figures of issue 31 item 4, measured on the shipped F-18 elevator pulse
    result = flown_scenario("f18-elevator-pulse")
    figure = new_figure((16.0, 12.0), layout=None)
    axes = _draw_run(figure, result.trace, "f18-elevator-pulse", [(e.name, e.time_s) for e in result.record.events])
    figure.draw_without_rendering()
    assert "throttle" not in axes
    low, high = axes["zoom"].get_xlim()
    assert low <= 1.0 and 3.0 < high <= 20.0  # the 2-s pulse from 1 s
    for key in LATERAL_PANELS:
        assert axes[key].get_ylim()[1] - axes[key].get_ylim()[0] >= 1.0
        assert any(text.get_text().startswith("no lateral motion") for text in axes[key].texts), key
    east_low, east_high = axes["track"].get_xlim()
    north_low, north_high = axes["track"].get_ylim()
    assert east_high - east_low < 0.2 * (north_high - north_low)


@pytest.mark.jsbsim
def test_a_lateral_pulse_keeps_its_lateral_panels(flown_scenario):
    result = flown_scenario("f18-aileron-pulse")
    axes = _draw_run(Figure(), result.trace, "f18-aileron-pulse", [])
    assert not any("no lateral motion" in text.get_text() for key in LATERAL_PANELS for text in axes[key].texts)
    low, high = axes["zoom"].get_xlim()
    assert low <= 1.0 and high >= 3.0
    assert "aileron" in [line.get_label() for line in axes["zoom"].lines]
    assert axes["track"].get_aspect() == 1.0  # the turn keeps its shape


def test_a_throttle_step_is_zoomed_on_the_throttle_scale():
    time_s = pulse_trace()["time_s"].to_numpy()
    trace = pulse_trace(throttle=np.where(time_s < 20.0, 0.64, 0.74))
    trace["fcs/elevator-pos-deg"] = -10.0  # the throttle is the only input
    _, axes = drawn(trace)
    low, high = axes["zoom"].get_xlim()
    assert low <= 20.0 < high <= 20.0 + 2 * ZOOM_MIN_S
    zoomed = axes["zoom throttle"]
    assert zoomed.get_ylim() == axes["throttle"].get_ylim()  # the scale labelled on the controls panel
    assert not zoomed.yaxis.get_visible()
    assert "throttle" in [text.get_text() for text in axes["zoom"].get_legend().get_texts()]


def test_a_long_run_read_chunk_by_chunk_zooms_at_full_resolution(tmp_path, monkeypatch):
    import sortie.runner.viz.plots as plots
    from sortie.runner.record.trace_writer import TraceWriter

    trace = pulse_trace(start_s=100.0, length_s=2.0, duration_s=400.0, rate_hz=20.0)
    writer = TraceWriter(tmp_path / "run", list(trace.columns), rows_per_chunk=1000)
    for row in trace.to_numpy():
        writer.append(row)
    path = writer.close()
    drawn_axes = {}
    monkeypatch.setattr(plots, "REDUCE_ABOVE_ROWS", 2_000)  # 8 001 rows: "long", read a chunk at a time
    monkeypatch.setattr(plots, "_draw_run", lambda figure, t, *a: drawn_axes.setdefault("axes", _draw_run(figure, t, *a)))
    plots.plot_trace_file(path, "long", tmp_path / "plot.png")

    axes = drawn_axes["axes"]
    low, high = axes["zoom"].get_xlim()
    assert low <= 100.0 and high >= 102.0
    q = next(line for line in axes["zoom rates"].lines if line.get_label() == "q")
    inside = (trace["time_s"] >= low) & (trace["time_s"] <= high)
    np.testing.assert_array_equal(q.get_xdata(), trace["time_s"][inside])  # every sample, not the envelope's
    assert len(axes["q"].lines[0].get_xdata()) < len(trace) / 2  # the whole run: reduced

    flat = trace.assign(**{"fcs/elevator-pos-deg": -10.0})  # no input: no zoom, long or short
    writer = TraceWriter(tmp_path / "flat", list(flat.columns), rows_per_chunk=1000)
    for row in flat.to_numpy():
        writer.append(row)
    drawn_axes.clear()
    plots.plot_trace_file(writer.close(), "flat", tmp_path / "flat.png")
    assert "zoom" not in drawn_axes["axes"]
