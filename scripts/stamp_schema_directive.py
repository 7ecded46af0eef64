"""Write the ``#:schema`` first line into every shipped scenario, sweep and the reference manifest.

Taplo and the Even Better TOML editor extension read it and check the file against the schema it
names, relative to the file: ``scenarios/*.toml`` -> ``../schemas/scenario.schema.json``. Run it
after adding a shipped file; ``tests/test_editor_schemas.py`` checks every shipped file has the line::

    python scripts/stamp_schema_directive.py
"""

from __future__ import annotations

from pathlib import Path

from sortie.runner.cli.schema import SCHEMA_DIR, schema_file_name
from sortie.schema import SCHEMA_DIRECTIVE as DIRECTIVE

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = {"scenarios/*.toml": "scenario", "sweeps/*.toml": "sweep", "references/manifest.toml": "manifest"}


def directive_line(kind: str) -> str:
    """The ``#:schema`` line of a shipped file: the path of its kind's schema, relative to the file."""
    return f"{DIRECTIVE}../{SCHEMA_DIR}/{schema_file_name(kind)}"


def stamp(path: Path, kind: str) -> bool:
    """Put the directive on the first line of ``path`` (replacing an older one); True when it changed."""
    text = path.read_text(encoding="utf-8")
    lines = text.split("\n")
    if lines[0].startswith(DIRECTIVE):
        lines = lines[1:]
    stamped = "\n".join([directive_line(kind), *lines])
    if stamped == text:
        return False
    path.write_text(stamped, encoding="utf-8")
    return True


def main() -> None:
    for pattern, kind in SHIPPED.items():
        for path in sorted(ROOT.glob(pattern)):
            if stamp(path, kind):
                print(f"stamped {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
