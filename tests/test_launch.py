"""The console script's start-up: Ctrl-C before the command line has imported is one line, exit 130."""

from __future__ import annotations

import subprocess
import sys

STOP_WHILE_IMPORTING = """
import importlib.abc, sys
class Stop(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name == "sortie.runner.cli":
            raise KeyboardInterrupt
sys.meta_path.insert(0, Stop())
from sortie.launch import main
sys.exit(main())
"""


def test_ctrl_c_while_the_command_line_imports_is_one_line():
    done = subprocess.run([sys.executable, "-c", STOP_WHILE_IMPORTING, "--help"], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 130
    assert done.stderr == "sortie: interrupted (Ctrl-C)\n" and done.stdout == ""


def test_the_launcher_runs_the_command_line():
    done = subprocess.run([sys.executable, "-m", "sortie", "--version"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stdout.startswith("sortie ")
