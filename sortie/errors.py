"""The project's error classes: one root, each subclass also the built-in it resembles."""


class SortieError(Exception):
    """Root of every error sortie raises on purpose."""


class ModelError(SortieError, ValueError):
    """An aircraft table file or aircraft name is invalid."""


class DaveMLError(ModelError):
    """A DAVE-ML file is malformed or uses an element or table form the reader does not translate."""


class SettingError(SortieError, ValueError):
    """An environment variable sortie reads (``SORTIE_PROJECT``, a ``SORTIE_MAX_*`` limit, ``JSBSIM_DEBUG``)
    holds a value it cannot use."""


class TrimError(SortieError, RuntimeError):
    """JSBSim's trimmer found no equilibrium at the requested condition."""


class ScenarioError(SortieError, ValueError):
    """A scenario file is invalid: unknown, missing or ill-typed key, or inconsistent contents."""


class AnalysisError(SortieError, ValueError):
    """A trace or linear model cannot be analysed as asked (too short, not excited, bad input)."""


class SweepError(SortieError, ValueError):
    """A sweep file is invalid: unknown or ill-typed key, bad key path, or inconsistent parameters."""


class RegressionMismatch(SortieError, AssertionError):
    """A trace moved from its reference history by more than the tolerances allow."""


class OutputError(SortieError, OSError):
    """An output cannot go where it was asked: an unsafe name, an unwritable folder, a busy run directory."""
