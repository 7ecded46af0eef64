"""A pytest fixture asserting in one line that a scenario matches its reference history.

Installed, sortie registers this module as a pytest plugin (the ``pytest11`` entry point), so the
fixture is there in every test; scenario names and references are the project's (the working
directory's ``scenarios/`` and ``references/``, or ``$SORTIE_PROJECT``'s: :mod:`sortie.project`)::

    def test_pulse_matches_reference(scenario_regression):
        scenario_regression.check("f18-elevator-pulse")

On a mismatch :class:`~sortie.errors.RegressionMismatch` is raised with the report table as its
message, and the obtained history and the plots are written beside the reference, as
``sortie check`` does.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from sortie import project
from sortie.errors import RegressionMismatch, ScenarioError

if TYPE_CHECKING:  # loaded by pytest in every session: the flying is imported when a check runs
    from sortie.analysis.regression import RegressionReport
    from sortie.runner.scenario.model import Scenario


class ScenarioRegression:
    """Checks scenarios against the reference store; runs go to a temporary folder."""

    def __init__(self, run_dir: Path, references_dir: Path | str | None = None,
                 scenarios_dir: Path | str | None = None) -> None:
        self.run_dir = Path(run_dir)
        self.references_dir = Path(references_dir) if references_dir is not None else project.references_dir()
        self.scenarios_dir = Path(scenarios_dir) if scenarios_dir is not None else project.scenarios_dir()

    def check(self, scenario: str | Path | Scenario, references_dir: Path | str | None = None,
              plots: bool = True) -> RegressionReport:
        """Fly ``scenario`` (a name, a scenario file or a Scenario) and compare it with its reference.

        Returns
        -------
        RegressionReport or MultiSourceReport
            When it passes (the latter for a multi-source reference, e.g. the NESC cases).

        Raises
        ------
        RegressionMismatch
            It does not pass (or has no reference); the message is the report table.
        """
        from sortie.runner.record.manifest import MANIFEST_NAME, load_manifest
        from sortie.runner.studies.check import check_scenario_reference

        references_dir = Path(references_dir) if references_dir is not None else self.references_dir
        scenario = self._scenario(scenario)
        result = check_scenario_reference(scenario, references_dir, self.run_dir,
                                          load_manifest(references_dir / MANIFEST_NAME), plots=plots)
        if not result.passed:
            message = result.report.format_table(failing_only=True)
            if result.obtained_path:
                message += f"\n  obtained history: {result.obtained_path}"
            message += "".join(f"\n  plot: {path}" for path in result.plot_paths)
            raise RegressionMismatch(message)
        return result.report

    def _scenario(self, scenario: str | Path | Scenario) -> Scenario:
        from sortie.runner.scenario.model import Scenario
        from sortie.runner.scenario.parse import load_scenario

        if isinstance(scenario, Scenario):
            return scenario
        path = project.find_file(scenario, project.SCENARIOS, self.scenarios_dir)
        if path is None:
            raise ScenarioError(f"{scenario}: no scenario of that name in {self.scenarios_dir} nor among the examples")
        return load_scenario(path)


@pytest.fixture
def scenario_regression(tmp_path_factory) -> ScenarioRegression:
    """``scenario_regression.check(name_or_file)``: assert a scenario matches its reference."""
    return ScenarioRegression(tmp_path_factory.mktemp("scenario-regression"))
