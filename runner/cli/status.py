"""Exit statuses of every ``sortie`` command."""

EXIT_OK = 0
EXIT_FAILURE = 1  # the command ran and the answer is "no" (trim failed, check failed, ...)
EXIT_BAD_INPUT = 2  # a file, name or value given to the command is invalid
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + SIGINT), as shells report it
