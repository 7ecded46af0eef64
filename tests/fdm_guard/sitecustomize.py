"""Record every ``jsbsim.FGFDMExec`` a child process of the test session creates.

tests/conftest.py puts this folder on ``PYTHONPATH`` and a folder in ``SORTIE_TEST_FDM_LOG`` for
the session, so Python processes the tests start (CLI subprocesses, sweep workers, dask workers)
run this at start-up. It imports nothing heavy: jsbsim's class is wrapped when (and if) the
process imports jsbsim, and each instance created leaves one empty file in the log folder, which
the conftest counts to fail an unmarked test whose children loaded a JSBSim model.
"""

import importlib.util
import itertools
import os
import sys

_LOG_DIR = os.environ.get("SORTIE_TEST_FDM_LOG")
_COUNT = itertools.count()


def _record_fdm() -> None:
    path = os.path.join(_LOG_DIR, f"{os.getpid()}-{next(_COUNT)}")
    with open(path, "x", encoding="ascii"):
        pass


def _wrap_fdm_class(module) -> None:
    base = module.FGFDMExec

    class FGFDMExec(base):
        def __new__(cls, *args, **kwargs):
            _record_fdm()
            return super().__new__(cls, *args, **kwargs)

    module.FGFDMExec = FGFDMExec


class _JSBSimFinder:
    """Finds jsbsim as the other finders do, and wraps its class once the module has run."""

    @classmethod
    def find_spec(cls, name, path=None, target=None):
        if name != "jsbsim":
            return None
        sys.meta_path.remove(cls)
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None:
            return spec
        exec_module = spec.loader.exec_module

        def exec_and_wrap(module):
            exec_module(module)
            _wrap_fdm_class(module)

        spec.loader.exec_module = exec_and_wrap
        return spec


if _LOG_DIR and os.path.isdir(_LOG_DIR):
    sys.meta_path.insert(0, _JSBSimFinder)
