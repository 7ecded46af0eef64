"""``python -m sortie``: the ``sortie`` command."""

import sys

try:
    from sortie.runner.cli import main
except KeyboardInterrupt:  # Ctrl-C while the command line itself is still importing
    print("sortie: interrupted (Ctrl-C)", file=sys.stderr)
    sys.exit(130)

sys.exit(main())
