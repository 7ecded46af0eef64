"""The console script's start-up: Ctrl-C before the command line has imported is one line, exit 130."""

from __future__ import annotations

import signal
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


SIGINT_WHILE_IMPORTING = """
import importlib.abc, os, signal, sys
class Signal(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name == "sortie.runner.cli":
            os.kill(os.getpid(), signal.SIGINT)
sys.meta_path.insert(0, Signal())
from sortie.launch import main
sys.exit(main())
"""


def test_ctrl_c_at_start_up_stops_a_background_job_too():
    # a background job inherits SIGINT ignored: the launcher installs its handler before importing
    done = subprocess.run([sys.executable, "-c", SIGINT_WHILE_IMPORTING, "--version"], capture_output=True, text=True,
                          timeout=60, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    assert done.returncode == 130, done.stderr
    assert done.stderr == "sortie: interrupted (Ctrl-C)\n" and done.stdout == ""
