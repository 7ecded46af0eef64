"""Sortie: the shared base of the aircraft, runner and analysis layers (version and errors)."""

from importlib.metadata import PackageNotFoundError, version

from sortie.errors import (
    AnalysisError,
    ModelError,
    ScenarioError,
    SortieError,
    TrimError,
)

try:
    __version__ = version("sortie")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"

__all__ = ["__version__", "SortieError", "AnalysisError", "ModelError", "ScenarioError", "TrimError"]
