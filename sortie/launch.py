"""The ``sortie`` console script and ``python -m sortie``: Ctrl-C (or SIGTERM) while the command
line is still importing ends with one line and exit 130, as it does during a command -- also in a
background job, which inherits SIGINT ignored; figures are drawn on Agg whatever ``MPLBACKEND`` says."""

import os
import signal
import sys


def main() -> int:
    """Import the command line, then run it; returns the exit status."""
    # every figure is drawn on an Agg canvas, never through pyplot: a MPLBACKEND set for other tools
    # (an uninstalled GUI or notebook backend) would only make matplotlib's import fail
    os.environ["MPLBACKEND"] = "agg"
    for signum in (signal.SIGINT, signal.SIGTERM):  # explicit, whatever was inherited: raise KeyboardInterrupt
        signal.signal(signum, signal.default_int_handler)
    try:
        from sortie.runner.cli import main as run_command_line
    except KeyboardInterrupt:
        print("sortie: interrupted (Ctrl-C)", file=sys.stderr)
        return 130  # EXIT_INTERRUPTED: its owner, runner/cli/status.py, is behind the import Ctrl-C stopped
    return run_command_line()
