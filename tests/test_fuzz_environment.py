"""The environment a command runs in, and the odd values and option spellings it is given (issue 27).

Each family here is fuzzed or listed case by case: ``SORTIE_PROJECT`` values and project folders
(defects 10 and 11), the other environment variables sortie reads (``SORTIE_MAX_*``,
``JSBSIM_DEBUG``) and some it does not (``HOME`` unset, ``COLUMNS``, ``TMPDIR``), odd values
(1e308, a 1 MB description, names no file can have), and the consistency of the commands' options
and help. Every bad input is one line, exit 2, and nothing is written where it was not asked.
Nothing here flies JSBSim except one 1-s run (the run.json size) and the read-only run folder's
analysis, which reuses the session's flown run.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sortie import project
from sortie.errors import ScenarioError, SettingError, SortieError
from sortie.runner.cli import _parser, main
from sortie.runner.cli.status import EXIT_BAD_INPUT, EXIT_MEANINGS, EXIT_OK
from sortie.runner.scenario.parse import parse_scenario

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "scenarios" / "f18-elevator-pulse.toml"


def one_line_error(capsys, command: str) -> str:
    """The command's error, checked to be one line of the project's shape with no Python type in it."""
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"sortie {command}: error: "), err
    assert "PosixPath" not in err and "Error: " not in err and "Traceback" not in err, err
    return err


@pytest.fixture
def empty_project(tmp_path, monkeypatch):
    """A working directory with nothing in it and no ``SORTIE_PROJECT``."""
    monkeypatch.delenv(project.PROJECT_ENV, raising=False)
    monkeypatch.chdir(tmp_path)
    return tmp_path


# -- defect 10: SORTIE_PROJECT names a missing folder or a file ---------------------------------------


@pytest.mark.parametrize("kind", ["missing", "file", "dangling link", "below a file"])
def test_a_project_that_is_no_folder_is_refused_and_never_made(empty_project, monkeypatch, capsys, kind):
    target = empty_project / "project"
    if kind == "file":
        target.write_text("not a folder")
    elif kind == "dangling link":
        target.symlink_to(empty_project / "gone")
    elif kind == "below a file":
        (empty_project / "file").write_text("")
        target = empty_project / "file" / "project"
    monkeypatch.setenv(project.PROJECT_ENV, str(target))
    before = sorted(p.name for p in empty_project.iterdir())
    assert main(["check", "--update", "f18-elevator-pulse", "--out", str(empty_project / "runs")]) == EXIT_BAD_INPUT
    err = one_line_error(capsys, "check")
    assert f"environment variable SORTIE_PROJECT: value {str(target)!r}" in err and "expected an existing project folder" in err
    assert sorted(p.name for p in empty_project.iterdir()) == before  # no project, no references/, no runs/
    for command in (["validate", "f18-elevator-pulse"], ["run", "f18-elevator-pulse", "--out", str(empty_project)],
                    ["sweep", "f18-pulse-amplitude", "--out", str(empty_project)]):
        assert main(command) == EXIT_BAD_INPUT
        assert "SORTIE_PROJECT" in one_line_error(capsys, command[0])
    with pytest.raises(SettingError):
        project.references_dir()


def test_a_quoted_tilde_in_the_project_variable_is_explained(empty_project, monkeypatch):
    monkeypatch.setenv(project.PROJECT_ENV, "~/no-such-project")
    with pytest.raises(SettingError, match=r"does not exist \(a quoted ~ is not expanded: give the full path\)"):
        project.project_dir()


def test_an_empty_project_variable_is_the_working_directory(empty_project, monkeypatch):
    monkeypatch.setenv(project.PROJECT_ENV, "")
    assert project.project_dir() == Path(".")
    (empty_project / "p").mkdir()
    monkeypatch.setenv(project.PROJECT_ENV, str(empty_project / "p"))
    assert project.scenarios_dir() == empty_project / "p" / "scenarios"


@settings(max_examples=100, deadline=None, database=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(value=st.one_of(st.text(alphabet=st.characters(blacklist_characters="\0", blacklist_categories=("Cs",)),
                               max_size=40),
                       st.sampled_from([".", "..", "/", "~", "-", " ", "x" * 300, "/dev/null", "a/../b", "scenarios"])))
def test_generated_project_variables_are_a_folder_or_one_line(empty_project, monkeypatch, capsys, value):
    """Whatever SORTIE_PROJECT holds, a name lookup either uses that folder or says in one line why not."""
    monkeypatch.setenv(project.PROJECT_ENV, value)
    try:
        usable = not value or Path(value).is_dir()
    except OSError:
        usable = False
    if usable:
        own = Path(value or ".") / "scenarios" / "f18-elevator-pulse.toml"
        assert project.resolve_file("f18-elevator-pulse") == (own if os.path.lexists(own) else EXAMPLE)
    else:
        with pytest.raises(SettingError, match=r"^environment variable SORTIE_PROJECT: value .*; expected an existing "
                                               r"project folder") as error:
            project.resolve_file("f18-elevator-pulse")
        assert "\n" not in str(error.value)
        assert main(["check", "--update", "f18-elevator-pulse"]) == EXIT_BAD_INPUT
        assert "SORTIE_PROJECT" in capsys.readouterr().err
    assert sorted(p.name for p in empty_project.iterdir()) == []


# -- defect 11: the project's own scenario file wins or fails loudly ----------------------------------


def _project_file(root: Path, kind: str) -> tuple[list[str], str]:
    """Makes ``scenarios/f18-elevator-pulse.toml`` (the example's name) broken as ``kind``; returns the
    command line and a part of its expected error."""
    scenarios = root / "scenarios"
    scenarios.mkdir()
    own = scenarios / "f18-elevator-pulse.toml"
    good = EXAMPLE.read_text()
    if kind == "not TOML":
        own.write_text("[scenario\n")
        return ["f18-elevator-pulse"], "not valid TOML"
    if kind == "invalid":
        own.write_text(good.replace("duration_s = 200.0", "duration_s = -1.0"))
        return ["f18-elevator-pulse"], "scenario.duration_s: value -1.0 is out of range"
    if kind == "a folder":
        own.mkdir()
        return ["f18-elevator-pulse"], "it is a folder"
    if kind == "dangling link":
        own.symlink_to(root / "gone.toml")
        return ["f18-elevator-pulse"], "no such scenario file"
    if kind == "not UTF-8":
        own.write_bytes(b"\xff\xfe")
        return ["f18-elevator-pulse"], "not UTF-8"
    if kind == "renamed":  # the file renamed, its [scenario] name kept: not found under its old name
        (scenarios / "mine.toml").write_text(good)
        own.unlink(missing_ok=True)
        return ["f18-elevator-pulse"], "scenarios/mine.toml has scenario.name = 'f18-elevator-pulse'"
    raise AssertionError(kind)


@pytest.mark.parametrize("kind", ["not TOML", "invalid", "a folder", "dangling link", "not UTF-8", "renamed"])
@pytest.mark.parametrize("command", ["validate", "check"])
def test_a_broken_project_scenario_never_falls_back_to_the_example(empty_project, capsys, kind, command):
    names, expected = _project_file(empty_project, kind)
    argv = [command, *names] + (["--out", str(empty_project / "runs")] if command == "check" else [])
    status = main(argv)
    out, err = capsys.readouterr()
    assert status != EXIT_OK, out + err
    assert "scenarios/f18-elevator-pulse.toml" in out + err or "scenarios/mine.toml" in out + err
    assert expected in out + err
    assert str(EXAMPLE) not in out + err  # the shipped example was not read
    assert not (empty_project / "runs").exists()  # nothing flown


@pytest.mark.parametrize("kind", ["not TOML", "a folder", "renamed"])
def test_a_broken_project_sweep_never_falls_back_to_the_example(empty_project, capsys, kind):
    sweeps = empty_project / "sweeps"
    sweeps.mkdir()
    own = sweeps / "f18-pulse-amplitude.toml"
    if kind == "not TOML":
        own.write_text("[sweep\n")
    elif kind == "a folder":
        own.mkdir()
    else:
        (sweeps / "mine.toml").write_text((ROOT / "sweeps" / "f18-pulse-amplitude.toml").read_text())
    assert main(["sweep", "f18-pulse-amplitude", "--out", str(empty_project / "runs"), "--quiet"]) == EXIT_BAD_INPUT
    err = one_line_error(capsys, "sweep")
    assert ("sweeps/mine.toml has sweep.name = 'f18-pulse-amplitude'" if kind == "renamed" else
            "sweeps/f18-pulse-amplitude.toml") in err
    assert not (empty_project / "runs").exists()


@pytest.mark.jsbsim
def test_a_project_scenario_is_its_file_name(empty_project, capsys):
    scenarios = empty_project / "scenarios"
    scenarios.mkdir()
    (scenarios / "mine.toml").write_text(EXAMPLE.read_text().replace('name = "f18-elevator-pulse"', 'name = "other"'))
    assert project.resolve_file("mine") == Path("scenarios/mine.toml")
    assert main(["validate", "mine"]) == EXIT_OK
    assert "scenarios/mine.toml: ok" in capsys.readouterr().out
    with pytest.raises(ScenarioError, match=r"^other: no scenarios/other\.toml, but scenarios/mine\.toml has "
                                            r"scenario\.name = 'other'.*rename the file to other\.toml"):
        project.resolve_file("other")
    assert project.resolve_file("f18-takeoff") == ROOT / "scenarios" / "f18-takeoff.toml"  # no project file: the example


@pytest.mark.parametrize("kind", ["missing", "file"])
def test_check_scenarios_must_name_an_existing_folder(empty_project, capsys, kind):
    folder = empty_project / "mine"
    if kind == "file":
        folder.write_text("")
    with pytest.raises(SystemExit) as exit_:
        main(["check", "f18-elevator-pulse", "--scenarios", str(folder), "--out", str(empty_project / "runs")])
    assert exit_.value.code == EXIT_BAD_INPUT  # was: the shipped example checked, as if the folder were empty
    assert "argument --scenarios: value" in one_line_error(capsys, "check")
    assert not (empty_project / "runs").exists()


def test_a_scenarios_entry_that_is_not_a_folder_is_refused(empty_project):
    (empty_project / "scenarios").write_text("")
    with pytest.raises(ScenarioError, match=r"^scenarios: not a folder; expected the project's folder of scenario files"):
        project.resolve_file("f18-elevator-pulse")


def test_shipped_examples_are_found_by_their_file_names():
    names = project.example_files(project.SCENARIOS)
    assert names == {p.stem: p for p in sorted((ROOT / "scenarios").glob("*.toml"))}
    assert set(project.example_files(project.SWEEPS)) == {p.stem for p in (ROOT / "sweeps").glob("*.toml")}


# -- other environment variables -----------------------------------------------------------------------


@pytest.mark.parametrize("variable", ["SORTIE_MAX_STEPS", "SORTIE_MAX_LOG_SAMPLES", "SORTIE_MAX_SWEEP_CASES"])
@pytest.mark.parametrize("value", ["abc", "", "-1", "0", "nan", "1e3x", " "])
def test_a_bad_limit_variable_is_bad_input(empty_project, monkeypatch, capsys, variable, value):
    monkeypatch.setenv(variable, value)
    command = ["sweep", "f18-pulse-amplitude", "--out", str(empty_project / "o")] if "SWEEP" in variable else \
        ["validate", "f18-elevator-pulse"]
    assert main(command) == EXIT_BAD_INPUT  # was exit 1: a plain SortieError
    err = one_line_error(capsys, command[0])
    assert f"environment variable {variable}: value {value!r} is not a positive number" in err


def test_a_bad_jsbsim_debug_level_is_one_line():
    from sortie.runner.flight import fdm

    os.environ["JSBSIM_DEBUG"] = "loud"
    try:
        with pytest.raises(SettingError, match=r"^environment variable JSBSIM_DEBUG: value 'loud' is not an integer"):
            fdm._debug_level()
    finally:
        del os.environ["JSBSIM_DEBUG"]
    assert fdm._debug_level() == 0


def _sortie(args: list[str], env: dict[str, str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sortie", *args], env=env, cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def _base_env() -> dict[str, str]:
    """This process's environment without the variables sortie reads (the test guards' own are kept)."""
    return {k: v for k, v in os.environ.items() if k != "SORTIE_PROJECT" and not k.startswith(("SORTIE_MAX_", "JSBSIM_"))}


@pytest.mark.jsbsim
@pytest.mark.parametrize("change", [
    {"HOME": None}, {"HOME": "/nonexistent/home"}, {"HOME": "/dev/null"}, {"TMPDIR": "/nonexistent/tmp"},
    {"COLUMNS": "0"}, {"COLUMNS": "abc"}, {"LANG": "C", "LC_ALL": "C"}, {"PATH": ""}, {"JSBSIM_DEBUG": "x"},
], ids=["HOME unset", "HOME missing", "HOME a device", "TMPDIR missing", "COLUMNS 0", "COLUMNS text", "C locale",
        "PATH empty", "JSBSIM_DEBUG text"])
def test_odd_environments_validate_and_trim_or_say_why(tmp_path, change):
    """A command in an odd environment works, or says in one line which variable is wrong (JSBSIM_DEBUG)."""
    env = _base_env()
    for key, value in change.items():
        env.pop(key, None) if value is None else env.__setitem__(key, value)
    scenario = tmp_path / "é scenario.toml"  # a non-ASCII path under the C locale
    shutil.copyfile(EXAMPLE, scenario)
    for command, output in ((["validate", str(scenario)], "ok"), (["linearize", str(scenario), "--json"], '"modes"')):
        done = _sortie(command, env, tmp_path)
        if "JSBSIM_DEBUG" in change:
            assert done.returncode == EXIT_BAD_INPUT and done.stderr.count("\n") == 1, done.stderr
            assert "environment variable JSBSIM_DEBUG: value 'x' is not an integer" in done.stderr
        else:
            assert done.returncode == EXIT_OK and output in done.stdout, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == [scenario.name]


@pytest.mark.parametrize("backend", ["nonsense", "module://not_installed", "TkAgg"])
def test_a_matplotlib_backend_set_for_other_tools_does_not_stop_a_plot(tmp_path, backend):
    env = _base_env() | {"MPLBACKEND": backend}
    done = _sortie(["quartic", "1", "2", "3", "4", "5", "--out", str(tmp_path)], env, tmp_path)
    assert done.returncode == EXIT_OK, done.stderr  # was: ValueError: Key backend: 'nonsense' is not a valid value
    assert (tmp_path / "quartic.png").read_bytes().startswith(b"\x89PNG")


def test_help_works_at_any_terminal_width(monkeypatch, capsys):
    for columns in ("1", "-5", "0", "abc", "100000"):
        monkeypatch.setenv("COLUMNS", columns)
        with pytest.raises(SystemExit) as exit_:
            main(["run", "--help"])
        assert exit_.value.code == 0 and "--no-plot" in capsys.readouterr().out


# -- odd values ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(("key", "value", "expected"), [
    ("mach", "1e308", "in [0, 10]"), ("mach", "10.5", "in [0, 10]"),
    ("altitude_ft", "1e308", "in [-2000, 1e+06]"), ("altitude_ft", "-1e6", "in [-2000, 1e+06]"),
])
def test_validate_refuses_the_flight_conditions_trim_refuses(capsys, key, value, expected):
    text = EXAMPLE.read_text().replace({"mach": "mach = 0.3", "altitude_ft": "altitude_ft = 5000.0"}[key],
                                       f"{key} = {value}")
    with pytest.raises(ScenarioError, match=rf"initial\.{key}: value {re.escape(repr(float(value)))} is out of range; expected a "
                                            rf"finite number {re.escape(expected)}$"):
        parse_scenario(text, "s.toml")
    option = {"mach": [f"--mach={value}", "--altitude-ft=1000"], "altitude_ft": ["--mach=0.5", f"--altitude-ft={value}"]}
    with pytest.raises(SystemExit) as exit_:
        main(["trim", "f18", *option[key]])
    assert exit_.value.code == EXIT_BAD_INPUT
    # the same bounds, from sortie.schema (a trim needs some speed: Mach 0 is open there)
    assert expected.replace("[0,", "(0,") in one_line_error(capsys, "trim")


def test_trim_refuses_the_flight_path_angles_a_scenario_refuses(capsys):
    with pytest.raises(ScenarioError, match=r"initial\.gamma_deg: value 1e\+308 is out of range; expected a finite "
                                            r"number in \[-90, 90\]$"):
        parse_scenario(EXAMPLE.read_text().replace("mach = 0.3", "mach = 0.3\ngamma_deg = 1e308"), "s.toml")
    with pytest.raises(SystemExit):
        main(["trim", "f18", "--mach", "0.5", "--altitude-ft", "1000", "--gamma-deg", "1e308"])  # was: JSBSim tried
    assert "expected a finite number in [-90, 90]" in one_line_error(capsys, "trim")


def test_the_bounds_have_one_owner():
    from sortie.runner.cli import options
    from sortie.schema import ALTITUDE_FT_RANGE, MACH_RANGE

    text = EXAMPLE.read_text()
    edge = text.replace("mach = 0.3", f"mach = {MACH_RANGE[1]}").replace("altitude_ft = 5000.0",
                                                                         f"altitude_ft = {ALTITUDE_FT_RANGE[1]}")
    initial = parse_scenario(edge, "s.toml").initial
    assert (initial.mach, initial.altitude_ft) == (MACH_RANGE[1], ALTITUDE_FT_RANGE[1])
    assert options.MACH(str(MACH_RANGE[1])) == MACH_RANGE[1]
    assert options.ALTITUDE_FT(str(ALTITUDE_FT_RANGE[0])) == ALTITUDE_FT_RANGE[0]
    with pytest.raises(argparse.ArgumentTypeError):
        options.ALTITUDE_FT(str(ALTITUDE_FT_RANGE[1] * 1.01))


@pytest.mark.jsbsim
def test_a_description_is_bounded_and_the_text_is_stored_once(tmp_path, capsys):
    from sortie.schema import DESCRIPTION_MAX_CHARS

    head = EXAMPLE.read_text().split('description = """', 1)
    rest = head[1].split('"""', 1)[1]

    def with_description(text: str, comment: str = "") -> str:
        return head[0] + f'description = "{text}"' + rest.replace("duration_s = 200.0", "duration_s = 1.0") + comment

    with pytest.raises(ScenarioError, match=rf"scenario\.description: value .* is {DESCRIPTION_MAX_CHARS + 1} "
                                            rf"characters long; expected a string of at most {DESCRIPTION_MAX_CHARS}"):
        parse_scenario(with_description("d" * (DESCRIPTION_MAX_CHARS + 1)), "s.toml")
    comment = "#" + "c" * 1_000_000 + "\n"  # a 1 MB comment: the text is kept, once
    path = tmp_path / "long.toml"
    path.write_text(with_description("d" * DESCRIPTION_MAX_CHARS, comment))
    scenario = parse_scenario(path.read_text(), str(path))
    assert "source_text" not in scenario.to_dict() and scenario.to_dict()["scenario_hash"] == scenario.scenario_hash()
    assert main(["run", str(path), "--out", str(tmp_path / "runs"), "--no-plot", "--quiet"]) == EXIT_OK
    record = tmp_path / "runs" / "f18-elevator-pulse" / "run.json"
    size = record.stat().st_size
    assert path.stat().st_size < size < path.stat().st_size + DESCRIPTION_MAX_CHARS + 200_000, size  # was 3x the text


@pytest.mark.parametrize("name", ["x" * 300, "x" * 256, "a\tb", "-", "..", "."])
@pytest.mark.parametrize("command", ["validate", "linearize", "sweep", "trim", "steady-roll", "modes", "freq", "view",
                                     "build-aircraft", "check"])
def test_names_no_file_can_have_are_one_line(empty_project, capsys, name, command):
    extra = {"trim": ["--mach", "0.5", "--altitude-ft", "100"], "steady-roll": ["--alphas", "5"],
             "sweep": ["--out", str(empty_project / "o")], "check": ["--out", str(empty_project / "o")],
             "build-aircraft": ["--check"]}.get(command, [])
    try:
        status = main([command, name, *extra])
    except SystemExit as exit_:  # argparse's refusal of the value
        status = exit_.code
    assert status == EXIT_BAD_INPUT
    one_line_error(capsys, command)
    assert sorted(p.name for p in empty_project.iterdir()) == []


def test_a_nul_in_a_file_name_is_shown_as_text(tmp_path):
    from sortie.schema import read_text

    with pytest.raises(ScenarioError, match=r"^'a\\x00b': not a file name \(embedded null byte\)"):
        read_text("a\0b", ScenarioError, "scenario file")
    with pytest.raises(ScenarioError, match=r": cannot read the scenario file: it is a folder; expected a scenario file$"):
        read_text(tmp_path, ScenarioError, "scenario file")  # not wrapped in "not a file name"


@pytest.mark.parametrize("argv", [
    ["examples", "--copy", "{file}"], ["examples", "--copy", "a\0b"],
    ["build-aircraft", "f18", "--out", "{file}"], ["build-aircraft", "f18", "--output", "a\0b"],
    ["modes", "{run}", "--out", "{file}"], ["freq", "{run}", "--out", "{file}"],
], ids=["copy into a file", "copy NUL", "build into a file", "build NUL (old spelling)", "modes into a file",
        "freq into a file"])
def test_output_folders_are_checked_before_anything_runs(tmp_path, capsys, argv):
    file = tmp_path / "file"
    file.write_text("")
    argv = [a.replace("{file}", str(file)).replace("{run}", str(tmp_path)) for a in argv]
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == EXIT_BAD_INPUT
    assert "expected a folder that can be written" in one_line_error(capsys, argv[0])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


# -- a read-only run folder ------------------------------------------------------------------------------


@pytest.fixture
def read_only_run(flown_scenario, tmp_path):
    """A copy of a flown run on a read-only file system (a tmpfs remounted read-only, as root), or in
    a folder without write permission (as another user)."""
    mount = tmp_path / "ro"
    mount.mkdir()
    if os.geteuid() == 0:
        made = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64m", "tmpfs", str(mount)], capture_output=True)
        if made.returncode != 0:
            pytest.skip(f"as root, a read-only folder needs a read-only mount: {made.stderr.decode().strip()}")
    run = flown_scenario("f18-elevator-pulse", copy_to=mount)
    if os.geteuid() == 0:
        subprocess.run(["mount", "-o", "remount,ro", str(mount)], check=True)
    else:
        run.run_dir.chmod(0o555)
    yield run.run_dir
    if os.geteuid() == 0:
        subprocess.run(["umount", str(mount)], check=True)
    else:
        run.run_dir.chmod(0o755)


@pytest.mark.jsbsim
@pytest.mark.parametrize("command", ["modes", "freq"])
def test_a_read_only_run_folder_is_refused_before_the_analysis(read_only_run, tmp_path, monkeypatch, capsys, command):
    import sortie.runner.studies.frequency_analysis as frequency_analysis
    import sortie.runner.studies.mode_analysis as mode_analysis

    def not_reached(*args, **kwargs):
        raise AssertionError("the analysis ran before the output folder was checked")

    monkeypatch.setattr(mode_analysis, "analyse_modes", not_reached)
    monkeypatch.setattr(frequency_analysis, "analyse_frequency", not_reached)
    assert main([command, str(read_only_run), "--no-linearize"]) == EXIT_BAD_INPUT
    err = one_line_error(capsys, command)
    assert str(read_only_run) in err and "--out names another" in err
    monkeypatch.undo()
    if command == "modes":  # the same run, its results written elsewhere
        out = tmp_path / "results"
        assert main(["modes", str(read_only_run), "--no-linearize", "--out", str(out)]) == EXIT_OK
        assert f"wrote {out / 'modes.json'}" in capsys.readouterr().out
        assert '"estimates"' in (out / "modes.json").read_text()
        assert not (read_only_run / "modes.json").exists()


# -- options and help: one spelling each, every option explained ---------------------------------------


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = _parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(commands.choices)


def test_each_option_has_one_visible_spelling_and_old_ones_still_parse():
    visible = {name: {s for a in sub._actions if a.help != argparse.SUPPRESS for s in a.option_strings}
               for name, sub in _subcommands().items()}
    spellings = set().union(*visible.values())
    assert "--no-plots" not in spellings and "--output" not in spellings
    assert {"--no-plot", "--out"} <= spellings
    parser = _parser()
    for old, new, dest in ((["check", "--no-plots"], ["check", "--no-plot"], "no_plots"),
                           (["freq", "r", "--no-plots"], ["freq", "r", "--no-plot"], "no_plots"),
                           (["build-aircraft", "--output", "o"], ["build-aircraft", "--out", "o"], "output")):
        assert getattr(parser.parse_args(old), dest) == getattr(parser.parse_args(new), dest) not in (None, False)


def test_every_option_has_help_and_shows_its_default():
    for name, sub in _subcommands().items():
        for action in sub._actions:
            if action.help == argparse.SUPPRESS or isinstance(action, argparse._HelpAction):
                continue
            assert action.help, f"sortie {name} {action.option_strings or action.dest}: no help"
            shown = action.default not in (None, False, True, [], argparse.SUPPRESS) and action.option_strings
            if shown and not isinstance(action, argparse.BooleanOptionalAction):
                assert "default" in action.help, f"sortie {name} {action.option_strings}: default {action.default!r} not shown"


def test_the_top_help_lists_the_exit_statuses(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    for status, meaning in EXIT_MEANINGS:
        assert f"  {status:<5d} {meaning}" in out
    assert [s for s, _ in EXIT_MEANINGS] == [0, 1, 2, 130]


@pytest.mark.jsbsim
def test_trim_help_lists_the_aircraft_it_accepts(capsys):
    from sortie.runner.flight.fdm import sortie_aircraft_names, stock_aircraft_names

    with pytest.raises(SystemExit):
        main(["trim", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    listed = set(re.findall(r"[\w.-]+", out.split("AIRCRAFT an aircraft by name:")[1].split("options:")[0]))
    assert set(sortie_aircraft_names() + stock_aircraft_names()) <= listed
    assert "f16_nesc" in out and "c172x" in out  # beyond the f18 and pss it used to name


@pytest.mark.parametrize(("argv", "message"), [
    (["run", "x.toml", "--port", "9000"], "argument --port: only with --live"),
    (["view", "runs/x", "--rrd", "x.rrd", "--port", "9000"], "argument --port: not with --rrd alone"),
])
def test_a_port_that_would_be_ignored_is_refused(tmp_path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    if argv[0] == "view":  # a run directory that exists, so that the port is what is wrong
        (tmp_path / "runs" / "x").mkdir(parents=True)
        (tmp_path / "runs" / "x" / "trace.parquet").write_bytes(b"")
    assert main(argv) == EXIT_BAD_INPUT
    assert message in one_line_error(capsys, argv[0])
    assert not (tmp_path / "x.rrd").exists()


@pytest.mark.parametrize(("given", "said"), [
    ([], "got 0; missing C4 C3 C2 C1 C0"), (["1", "2", "3"], "got 3; missing C1 C0"), (["1"] * 6, "got 6"),
])
def test_quartic_says_how_many_coefficients_are_missing(capsys, given, said):
    with pytest.raises(SystemExit) as exit_:
        main(["quartic", *given])
    assert exit_.value.code == EXIT_BAD_INPUT
    err = one_line_error(capsys, "quartic")
    assert f"argument C4: expected 5 values C4 C3 C2 C1 C0, {said}" in err and "required: C\n" not in err


@pytest.mark.parametrize("argv", [["modes", "no-such-run", "--class", "V"], ["freq", "no-such-run", "--category", "D"]])
def test_flying_qualities_choices_are_checked_first(capsys, argv):
    with pytest.raises(SystemExit) as exit_:
        main(argv)  # the run directory does not even exist: the choice is what is reported
    assert exit_.value.code == EXIT_BAD_INPUT
    assert "invalid choice" in one_line_error(capsys, argv[0])


def test_the_written_out_choices_match_their_owners():
    from sortie.analysis.flying_qualities import CATEGORIES, CLASSES
    from sortie.runner.cli import options
    from sortie.runner.viz.rerun_sink import DEFAULT_PORT

    assert (options.AIRCRAFT_CLASSES, options.FLIGHT_PHASE_CATEGORIES) == (CLASSES, CATEGORIES)
    assert options.RERUN_DEFAULT_PORT == DEFAULT_PORT
    from sortie.analysis.identification import WEIGHTINGS
    from sortie.analysis.measured_identification import ERROR_BARS

    assert options.ERROR_BARS == ERROR_BARS and set(options.WEIGHTINGS) == set(WEIGHTINGS)


def test_errors_of_the_environment_are_bad_input():
    from sortie.runner.cli import BAD_INPUT_ERRORS

    assert issubclass(SettingError, SortieError) and issubclass(SettingError, ValueError)
    assert SettingError in BAD_INPUT_ERRORS
