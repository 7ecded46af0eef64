"""``python -m sortie``: the ``sortie`` command."""

import sys

from sortie.launch import main

sys.exit(main())
