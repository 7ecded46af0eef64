"""Exit statuses of every ``sortie`` command."""

EXIT_OK = 0
EXIT_FAILURE = 1  # the command ran and the answer is "no" (trim failed, check failed, ...)
EXIT_BAD_INPUT = 2  # a file, name or value given to the command is invalid
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + SIGINT), as shells report it

# What each status means, as ``sortie --help`` lists them
EXIT_MEANINGS = (
    (EXIT_OK, "done; the answer is yes"),
    (EXIT_FAILURE, "the command ran and the answer is no: a run failed, a check failed, no trim"),
    (EXIT_BAD_INPUT, "bad input: an invalid file, name, value, option or environment variable, or an output "
                     "that cannot be written"),
    (EXIT_INTERRUPTED, "interrupted (Ctrl-C); what was written so far is kept"),
)
