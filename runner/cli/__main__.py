import sys

from sortie.runner.cli import main

sys.exit(main())
