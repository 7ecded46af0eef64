"""Summary tables: boxed (rich) on a terminal, plain and copyable otherwise.

When standard output is not a terminal (a pipe, a file, CI logs) a table is printed as aligned
columns of plain text, one line per row, nothing folded or cut, so a path can be copied whole.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence


def print_table(title: str, columns: Sequence[str], rows: Sequence[Sequence[str]], quiet: bool = False) -> None:
    """Print ``rows`` under ``columns``; cells are plain strings (no markup)."""
    if quiet:
        return
    if sys.stdout.isatty():
        from rich.console import Console
        from rich.table import Table

        table = Table(title=title)
        for column in columns:
            table.add_column(column, overflow="fold")
        for row in rows:
            table.add_row(*row)
        Console().print(table, markup=False, highlight=False)
        return
    widths = [max(len(str(cell)) for cell in column) for column in zip(columns, *rows)]
    print(title)
    for row in (columns, *rows):
        print("  ".join(str(cell).ljust(width) for cell, width in zip(row, widths)).rstrip())
