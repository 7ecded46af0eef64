"""A project's files are found from the working directory (or $SORTIE_PROJECT); shipped examples by name."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from sortie import project
from sortie.errors import ScenarioError, SweepError
from sortie.runner.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_the_project_is_the_working_directory_or_the_environment_variable(tmp_path, monkeypatch):
    monkeypatch.delenv(project.PROJECT_ENV, raising=False)
    monkeypatch.chdir(tmp_path)
    assert project.references_dir().resolve() == tmp_path / "references"
    assert project.scenarios_dir().resolve() == tmp_path / "scenarios"
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.setenv(project.PROJECT_ENV, str(tmp_path / "elsewhere"))
    assert project.references_dir() == tmp_path / "elsewhere" / "references"


def test_the_reference_store_and_manifest_default_to_the_project_not_the_package(tmp_path, monkeypatch):
    from sortie.runner.record.manifest import load_manifest
    from sortie.runner.record.references import list_references

    monkeypatch.delenv(project.PROJECT_ENV, raising=False)
    monkeypatch.chdir(tmp_path)
    assert list_references() == []  # the repository's references/ is not looked at
    assert Path(load_manifest().source).resolve() == tmp_path / "references" / "manifest.toml"
    monkeypatch.chdir(ROOT)
    assert "f18-elevator-pulse" in list_references()


def test_every_shipped_scenario_and_sweep_is_an_example_by_its_name():
    for kind, table in ((project.SCENARIOS, "scenario"), (project.SWEEPS, "sweep")):
        files = project.example_files(kind)
        on_disk = sorted((ROOT / kind).glob("*.toml"))
        assert len(files) == len(on_disk) > 0
        for name, path in files.items():
            assert tomllib.loads(path.read_text())[table]["name"] == name


def test_names_resolve_to_the_project_first_then_the_examples(tmp_path, monkeypatch):
    monkeypatch.delenv(project.PROJECT_ENV, raising=False)
    monkeypatch.chdir(tmp_path)
    example = project.resolve_file("f18-elevator-pulse")
    assert example.resolve() == (ROOT / "scenarios" / "f18-elevator-pulse.toml").resolve()
    own = tmp_path / "scenarios" / "f18-elevator-pulse.toml"
    own.parent.mkdir()
    own.write_text(example.read_text().replace('name = "f18-elevator-pulse"', 'name = "mine"'))
    assert project.resolve_file("f18-elevator-pulse") == Path("scenarios/f18-elevator-pulse.toml")  # its file name
    assert project.resolve_file("f18-pulse-amplitude", project.SWEEPS).name == "f18-pulse-amplitude.toml"
    assert project.resolve_file("some/file.toml") == Path("some/file.toml")  # a path stays a path
    with pytest.raises(ScenarioError, match=r"^no-such: neither a file nor the name of a scenario in scenarios "
                                            r"or the shipped examples"):
        project.resolve_file("no-such")
    with pytest.raises(SweepError, match="name of a sweep"):
        project.resolve_file("no-such", project.SWEEPS)


@pytest.mark.jsbsim
def test_validate_and_check_take_example_names_from_an_empty_directory(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv(project.PROJECT_ENV, raising=False)
    monkeypatch.chdir(tmp_path)
    assert main(["validate", "f18-elevator-pulse", "f18-takeoff"]) == 0
    assert "f18-elevator-pulse.toml: ok" in capsys.readouterr().out
    assert main(["check"]) == 2  # no references in this project (the repository's are not used)
    assert f"no references in {Path('references')}" in capsys.readouterr().err


def test_examples_lists_the_names_and_copies_a_project(tmp_path, capsys):
    assert main(["examples"]) == 0
    out = capsys.readouterr().out
    assert "  f18-elevator-pulse\n" in out and "  f18-static-margin\n" in out and "  pss\n" in out
    assert out.split("built from DAVE-ML models")[1].split("\n")[1:3] == ["  f16_nesc", "  f16_nesc_gnc"]
    assert main(["examples", "--copy", str(tmp_path)]) == 0
    assert sorted(p.name for p in (tmp_path / "scenarios").iterdir()) == sorted(p.name for p in (ROOT / "scenarios").iterdir())
    assert (tmp_path / "sweeps" / "f18-pulse-amplitude.toml").is_file()


def test_the_distribution_is_sortie_flight_with_the_plugin_and_the_command():
    from importlib.metadata import distribution

    import sortie

    dist = distribution("sortie-flight")
    assert sortie.__version__ == dist.version != "0+unknown"
    points = {(e.group, e.name): e.value for e in dist.entry_points}
    assert points[("pytest11", "sortie")] == "sortie.runner.pytest_plugin"
    assert points[("console_scripts", "sortie")] == "sortie.launch:main"
    assert dist.metadata["License-Expression"] == "LGPL-2.1-or-later"
    assert (ROOT / "LICENSE").read_text().lstrip().startswith("GNU LESSER GENERAL PUBLIC LICENSE\n                       Version 2.1")
    assert (ROOT / "sortie" / "py.typed").is_file()


def test_the_settings_file_gives_the_plot_defaults(tmp_path, monkeypatch):
    from sortie.project import ProjectSettings, project_settings

    monkeypatch.setenv("SORTIE_PROJECT", str(tmp_path))
    assert project_settings() == ProjectSettings(run_plot=True, sweep_plot=True)  # no file: defaults
    (tmp_path / "sortie.toml").write_text("[sweep]\nplot = false\n")
    assert project_settings() == ProjectSettings(run_plot=True, sweep_plot=False)
    (tmp_path / "sortie.toml").write_text("[run]\nplot = false\n[sweep]\nplot = true\n")
    assert project_settings().to_dict() == {"run": {"plot": False}, "sweep": {"plot": True}}


@pytest.mark.parametrize(("text", "message"), [
    ("[run]\nplots = false\n", r"run\.plots: unknown key 'plots'.*did you mean 'plot'"),
    ("[run]\nplot = 0\n", r"run\.plot: value 0 is not a boolean; expected true or false"),
    ("[walk]\nplot = false\n", r"walk: unknown key 'walk'"),
    ("[run\n", r"not valid TOML"),
], ids=["unknown key", "not a boolean", "unknown table", "not TOML"])
def test_a_bad_settings_file_is_one_line_naming_file_and_key(tmp_path, monkeypatch, capsys, text, message):
    from sortie.project import project_settings

    monkeypatch.setenv("SORTIE_PROJECT", str(tmp_path))
    (tmp_path / "sortie.toml").write_text(text)
    with pytest.raises(ScenarioError, match=message):
        project_settings()
    assert main(["sweep", "f18-pulse-amplitude", "--out", str(tmp_path)]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and str(tmp_path / "sortie.toml") in error


def test_sweep_takes_its_plot_default_from_the_settings_file(tmp_path, monkeypatch):
    import sortie.runner.studies.sweep as sweep_module

    asked = []

    class Stop(Exception):
        pass

    def fake_run_sweep(sweep, out, **options):
        asked.append(options["plot"])
        raise Stop

    monkeypatch.setenv("SORTIE_PROJECT", str(tmp_path))
    monkeypatch.setattr(sweep_module, "run_sweep", fake_run_sweep)
    (tmp_path / "sortie.toml").write_text("[sweep]\nplot = false\n")
    for options in ([], ["--plot"], ["--no-plot"]):
        with pytest.raises(Stop):
            main(["sweep", "f18-pulse-amplitude", "--out", str(tmp_path), "--quiet", *options])
    assert asked == [False, True, False]
