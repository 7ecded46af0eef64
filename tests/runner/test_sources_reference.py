"""Multi-source references: import CSV histories through a mapping, store, read, check from the CLI."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import stat
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sortie.errors import AnalysisError
from sortie.runner.cli import check as check_cli
from sortie.runner.record.csv_import import load_column_mapping
from sortie.runner.record.manifest import MANIFEST_NAME
from sortie.runner.record.references import list_references
from sortie.runner.record.sources import (
    SOURCES_DIR,
    SOURCES_NAME,
    import_sources,
    is_sources_reference,
    read_sources_reference,
)
from sortie.runner.scenario.parse import load_scenario
from sortie.runner.studies.check import update_reference

ROOT = Path(__file__).resolve().parents[2]
MAPPING = """time_column = "t"
[columns]
"h_m" = { signal = "position/h-sl-ft", convert = "m->ft" }
"vd" = "velocities/v-down-fps"
"""


def write_csv(path: Path, offset_m: float = 0.0, with_vd: bool = True) -> Path:
    t = np.arange(0.0, 3.01, 0.1)
    table = {"t": t, "h_m": (30000.0 - 16.087 * t**2) * 0.3048 + offset_m, "other": 1.0}
    if with_vd:
        table["vd"] = 32.17 * t
    pd.DataFrame(table).to_csv(path, index=False)
    return path


@pytest.fixture
def mapping(tmp_path):
    path = tmp_path / "map.toml"
    path.write_text(MAPPING, encoding="utf-8")
    return load_column_mapping(path)


def test_import_keeps_the_mapped_columns_each_source_has(tmp_path, mapping):
    files = {"sim-a": write_csv(tmp_path / "a.csv"), "sim-b": write_csv(tmp_path / "b.csv", 0.3, with_vd=False)}
    meta = import_sources("drop", files, mapping, tmp_path / "refs", {"sim-a": "repo@abc:a.csv"}, "two sims")
    assert [entry.signals for entry in meta.sources] == [("position/h-sl-ft", "velocities/v-down-fps"),
                                                        ("position/h-sl-ft",)]
    assert meta.sources[0].origin == "repo@abc:a.csv" and meta.sources[1].origin == str(files["sim-b"])
    assert list_references(tmp_path / "refs") == ["drop"] and is_sources_reference(tmp_path / "refs" / "drop")
    reference = read_sources_reference(tmp_path / "refs", "drop")
    assert list(reference.traces["sim-b"].columns) == ["time_s", "position/h-sl-ft"]
    assert reference.traces["sim-b"]["position/h-sl-ft"].iloc[0] == pytest.approx(30000.0 + 0.3 / 0.3048)
    stored = json.loads((tmp_path / "refs" / "drop" / SOURCES_NAME).read_text(encoding="utf-8"))
    assert stored["mapping"]["units"] == {"h_m": "m->ft"} and len(stored["sources"][0]["sha256"]) == 64


@pytest.mark.parametrize("umask", [0o022, 0o002], ids=["umask-022", "umask-002"])
def test_an_imported_reference_follows_the_umask(tmp_path, mapping, umask):
    """The folder is made under a temporary name first (mkdtemp: 0700); it ends with mkdir's mode."""
    previous = os.umask(umask)
    try:
        import_sources("drop", {"sim-a": write_csv(tmp_path / "a.csv")}, mapping, tmp_path / "refs")
    finally:
        os.umask(previous)
    folder = tmp_path / "refs" / "drop"
    modes = {path.name: stat.S_IMODE(path.stat().st_mode) for path in (folder, *folder.iterdir())}
    assert modes == {"drop": 0o777 & ~umask, SOURCES_DIR: 0o777 & ~umask, SOURCES_NAME: 0o666 & ~umask}


def test_import_errors(tmp_path, mapping):
    (tmp_path / "none.csv").write_text("t,x\n0,1\n", encoding="utf-8")
    with pytest.raises(AnalysisError, match="none of the mapped columns"):
        import_sources("drop", {"a": tmp_path / "none.csv"}, mapping, tmp_path / "refs")
    with pytest.raises(AnalysisError, match="source name"):
        import_sources("drop", {"../x": write_csv(tmp_path / "a.csv")}, mapping, tmp_path / "refs")
    with pytest.raises(AnalysisError, match="no CSV files"):
        import_sources("drop", {}, mapping, tmp_path / "refs")
    assert not (tmp_path / "refs" / "drop").exists()  # nothing half-written


def test_a_sources_reference_is_not_overwritten_by_a_flight(tmp_path):
    store = tmp_path / "refs"
    shutil.copytree(ROOT / "references" / "nesc-01-dropped-sphere", store / "nesc-01-dropped-sphere")
    with pytest.raises(AnalysisError, match="a multi-source reference"):
        update_reference(load_scenario(ROOT / "scenarios" / "nesc-01-dropped-sphere.toml"), store)


def cli(*argv: str) -> int:
    parser = argparse.ArgumentParser(prog="sortie")
    check_cli.add_commands(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["check", *argv])
    return args.handler(args)


@pytest.fixture
def short_drop(tmp_path) -> Path:
    """Case 1 shortened to 3 s at 100 Hz."""
    text = (ROOT / "scenarios" / "nesc-01-dropped-sphere.toml").read_text(encoding="utf-8")
    path = tmp_path / "drop.toml"
    path.write_text(text.replace("duration_s = 30.0", "duration_s = 3.0").replace("rate_hz = 1000.0", "rate_hz = 100.0"),
                    encoding="utf-8")
    return path


@pytest.mark.jsbsim
def test_cli_checks_against_several_csv_files_and_stores_them(tmp_path, short_drop, capsys):
    store = tmp_path / "refs"
    store.mkdir()
    shutil.copy(ROOT / "references" / MANIFEST_NAME, store / MANIFEST_NAME)
    (tmp_path / "map.toml").write_text(MAPPING, encoding="utf-8")
    low, high = (write_csv(tmp_path / f"{name}.csv", offset, with_vd=False) for name, offset in (("low", -0.5), ("high", 0.5)))
    common = ["--mapping", str(tmp_path / "map.toml"), "--references", str(store), "--out", str(tmp_path / "runs")]
    assert cli(str(short_drop), "--against", str(low), str(high), *common, "--no-plots") == 0  # within +-0.5 m
    assert "2 sources from CSV files" in capsys.readouterr().out
    with pytest.raises(AnalysisError, match="the same stem 'low'"):
        cli(str(short_drop), "--against", str(low), str(tmp_path / "runs" / "low.csv"), *common)
    assert cli(str(short_drop), "--against", str(low), str(high), *common, "--update") == 0
    assert "imported 2 sources" in capsys.readouterr().out
    assert cli(str(short_drop), *common[2:]) == 0  # now a stored reference, checked like any other
    assert "PASS against 2 sources" not in capsys.readouterr().out  # passing: only the summary
    above = write_csv(tmp_path / "above.csv", 1.0, with_vd=False)
    assert cli(str(short_drop), "--against", str(above), str(high), *common) == 1  # obtained below both
    out = capsys.readouterr().out
    assert "position/h-sl-ft" in out and "OUTSIDE" in out
    assert (tmp_path / "runs" / "nesc-01-dropped-sphere" / "position_h-sl-ft.png").is_file()


@pytest.mark.jsbsim
def test_cli_passes_a_known_outside_signal_and_says_why(tmp_path, short_drop, capsys):
    store = tmp_path / "refs"
    store.mkdir()
    (tmp_path / "map.toml").write_text(MAPPING, encoding="utf-8")
    above, high = (write_csv(tmp_path / f"{name}.csv", offset, with_vd=False) for name, offset in (("above", 1.0), ("high", 0.5)))
    common = ["--references", str(store), "--out", str(tmp_path / "runs"), "--no-plots"]
    assert cli(str(short_drop), "--against", str(above), str(high), "--mapping", str(tmp_path / "map.toml"),
               "--update", *common) == 0
    capsys.readouterr()
    manifest = store / MANIFEST_NAME

    def declare(by: float) -> None:
        manifest.write_text('[scenarios.nesc-01-dropped-sphere.known_outside]\n'
                            f'"position/h-sl-ft" = {{ by = {by}, cause = "the sources start higher" }}\n', encoding="utf-8")

    declare(3.0)  # the run lies about 0.5 m (1.6 ft) below both sources
    assert cli(str(short_drop), *common, "--junit", str(tmp_path / "junit.xml")) == 0
    out = capsys.readouterr().out
    assert "PASS, 1 known outside" in out and "outside (known: the sources start higher; by <= 3)" in out
    assert "known outside: position/h-sl-ft" in out and "(known)" in out and "1 passed, 0 failed" in out
    assert "the sources start higher" in (tmp_path / "junit.xml").read_text(encoding="utf-8")
    assert cli(str(short_drop), *common, "--json") == 0
    (row,) = json.loads(capsys.readouterr().out)[0]["report"]["rows"][:1]
    assert row["signal"] == "position/h-sl-ft" and row["result"] == "known outside" and not row["within"]
    assert row["known"] == {"by": 3.0, "cause": "the sources start higher"} and 1.0 < row["outside_max"] < 3.0
    declare(0.1)  # further outside than declared
    assert cli(str(short_drop), *common) == 1
    assert "outside by more than its known bound 0.1" in capsys.readouterr().out
    manifest.write_text("", encoding="utf-8")  # not declared: outside fails as before
    assert cli(str(short_drop), *common) == 1
    assert "OUTSIDE" in capsys.readouterr().out
