"""The linear toolkit's commands: exit status, JSON on stdout, the PNG written, bad input."""

from __future__ import annotations

import json

import pytest
from numpy.testing import assert_allclose

from sortie.runner.cli import main

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
EXIT_OK, EXIT_BAD_INPUT = 0, 2
LONGITUDINAL = ["1", "4.5898", "21.653584", "0.251526", "0.18792"]


def run_json(capsys, argv: list[str]) -> dict:
    assert main(argv + ["--json"]) == EXIT_OK
    captured = capsys.readouterr()
    result = json.loads(captured.out)  # nothing but JSON on stdout
    with open(result["plot"], "rb") as file:
        assert file.read(8) == PNG_MAGIC
    return result


def test_quartic_longitudinal(capsys, tmp_path):
    result = run_json(capsys, ["quartic", *LONGITUDINAL, "--out", str(tmp_path)])
    assert_allclose([result["short_period"]["omega_n"], result["short_period"]["zeta"]], [4.648, 0.493], rtol=1e-3)
    assert_allclose([result["phugoid"]["omega_n"], result["phugoid"]["zeta"]], [0.0933, 0.0525], rtol=1e-3)
    assert result["plot"] == str(tmp_path / "quartic.png")


def test_quartic_lateral(capsys, tmp_path):
    result = run_json(capsys, ["quartic", "1", "102", "202", "201", "100", "--lateral", "--out", str(tmp_path)])
    assert_allclose(result["dutch_roll"]["omega_n"], 1.0, rtol=1e-9)
    assert_allclose(result["dutch_roll"]["zeta"], 0.5, rtol=1e-9)
    assert_allclose([result["roll"]["root"], result["spiral"]["root"]], [-100.0, -1.0], rtol=1e-9)


def test_quartic_text_output(capsys, tmp_path):
    assert main(["quartic", *LONGITUDINAL, "--out", str(tmp_path)]) == EXIT_OK
    out = capsys.readouterr().out
    assert "short period" in out and "ωn = 4.64758" in out and "wrote" in out


def test_quartic_accepts_negative_coefficients(capsys, tmp_path):
    # (s + 4)(s - 0.05)(s^2 + 0.6 s + 4): divergent spiral, a negative C0
    result = run_json(capsys, ["quartic", "1", "4.55", "6.17", "15.68", "-0.8", "--lateral", "--out", str(tmp_path)])
    assert_allclose(result["spiral"]["root"], 0.05, rtol=1e-9)
    assert_allclose(result["spiral"]["time_to_double"], 13.862943611198906, rtol=1e-9)  # ln 2 / 0.05


def test_lateral_flag_on_a_longitudinal_quartic_is_bad_input(capsys, tmp_path):
    assert main(["quartic", *LONGITUDINAL, "--lateral", "--out", str(tmp_path)]) == EXIT_BAD_INPUT
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    assert "sortie quartic: error:" in captured.err
    assert "expected one complex pair" in captured.err and "found 2 complex pair(s)" in captured.err
    assert not (tmp_path / "quartic-lateral.png").exists()


@pytest.mark.parametrize("kind", ["impulse", "step", "doublet", "ideal-doublet", "ramp"])
def test_tf_response_with_negative_numerator(capsys, tmp_path, kind):
    result = run_json(capsys, ["tf-response", "--num", "-1.2", "0.5", "--den", "1", "3", "5", "--input", kind,
                               "--out", str(tmp_path)])
    assert result["num"] == [-1.2, 0.5] and result["input"] == kind
    assert result["peak_abs"] > 0


def test_tf_response_step_final_value(capsys, tmp_path):
    result = run_json(capsys, ["tf-response", "--num", "2", "--den", "1", "1", "--duration", "30", "--out",
                               str(tmp_path)])
    assert_allclose(result["final_value"], 2.0, rtol=1e-9)


def test_bode_margins(capsys, tmp_path):
    import control

    result = run_json(capsys, ["bode", "--num", "1", "3", "--den", "1", "5", "17", "33", "28", "--out", str(tmp_path)])
    gm, pm, *_ = control.stability_margins(control.tf([1, 3], [1, 5, 17, 33, 28]))
    assert_allclose(result["margins"]["gain_margin"], gm, rtol=1e-9)
    assert result["margins"]["phase_margin_deg"] is None  # |G| < 1 everywhere: infinite, null in JSON


def test_rlocus_crossing(capsys, tmp_path):
    result = run_json(capsys, ["rlocus", "--num", "1", "3", "--den", "1", "5", "17", "33", "28", "--out", str(tmp_path)])
    assert_allclose(result["crossing_gains"], [14.426406871192883], rtol=1e-9)


def test_pzmap(capsys, tmp_path):
    result = run_json(capsys, ["pzmap", "--num", "2", "5", "1", "--den", "1", "3", "5", "--out", str(tmp_path)])
    assert_allclose(sorted(z["real"] for z in result["zeros"]), [-2.280776406404415, -0.21922359359558485], rtol=1e-9)


def test_b747_shows_the_static_margin_observation(capsys, tmp_path):
    result = run_json(capsys, ["b747", "--out", str(tmp_path)])
    for name in ("impulse", "ideal-doublet", "doublet"):
        assert result["peak_u"][name]["0.6633"] < result["peak_u"][name]["0.2211"]
        assert result["speed_response_reduced"][name] is True


def test_b747_text_prints_peaks(capsys, tmp_path):
    assert main(["b747", "--out", str(tmp_path)]) == EXIT_OK
    out = capsys.readouterr().out
    assert "SM 0.2211: 62.477" in out and "SM 0.6633: 23.416" in out


def test_smd(capsys, tmp_path):
    result = run_json(capsys, ["smd", "--out", str(tmp_path)])
    assert_allclose([result["omega_n"], result["zeta"], result["step_steady_state"]], [1.0, 0.5, 0.5], rtol=1e-12)


def test_servo(capsys, tmp_path):
    result = run_json(capsys, ["servo", "--out", str(tmp_path)])
    assert_allclose(result["margins"]["gain_margin"], 2.0, rtol=1e-9)
    assert result["stable"] and result["step_info"]["Overshoot"] > 0
    assert "no numbers" in result["parameters_source"]


@pytest.mark.parametrize("argv, message", [
    pytest.param(["tf-response", "--num", "1", "2", "3", "--den", "1", "2"], "improper", id="improper"),
    pytest.param(["bode", "--num", "1", "--den", "0"], "identically zero", id="zero-den"),
    pytest.param(["smd", "--mass", "-2"], "mass", id="negative-mass"),
    pytest.param(["servo", "--tm", "-1"], "T_M", id="negative-time-constant"),
])
def test_bad_values_exit_2(capsys, tmp_path, argv, message):
    assert main(argv + ["--out", str(tmp_path)]) == EXIT_BAD_INPUT
    assert message in capsys.readouterr().err


def test_unparseable_number_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["quartic", "1", "2", "x", "4", "5"])
    assert exit_info.value.code == EXIT_BAD_INPUT
