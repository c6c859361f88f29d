"""Write constraints.txt, the locked set of ``make demo`` and ``make test``, from a venv.

``make lock`` runs it on ``.venv-latest`` after ``make test-latest`` passed there, so the lock
is always a set the whole suite passed on. Every installed distribution is pinned (``pip
freeze --all``: pip, setuptools and wheel too, the build backend of the editable install);
the package itself (editable) is not. The file is constraints, not requirements: a package
the platform does not need (none today on Linux) is simply not installed.

Usage: python tools/write_lock.py VENV OUT
"""

from __future__ import annotations

import datetime
import os
import platform
import subprocess
import sys
from pathlib import Path

HEADER = """\
# The locked set of `make demo` and `make test` (and so of CI): every package pinned.
# Regenerate with `make lock` (a fresh resolve of pyproject.toml's ranges into .venv-latest,
# the whole suite run there, then this file written from it). Do not edit by hand.
# Resolved {date} on CPython {python} ({machine}).
"""


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: python tools/write_lock.py VENV OUT", file=sys.stderr)
        return 2
    venv, out = Path(argv[0]), Path(argv[1])
    python = venv / "bin" / "python"
    if not python.exists():
        print(f"error: no interpreter at {python}", file=sys.stderr)
        return 2
    frozen = subprocess.run([str(python), "-m", "pip", "freeze", "--all", "--exclude-editable"],
                            check=True, capture_output=True, text=True).stdout
    version = subprocess.run([str(python), "-c", "import platform; "
                              "print(platform.python_version())"],
                             check=True, capture_output=True, text=True).stdout.strip()
    pins = sorted((line for line in frozen.splitlines()
                   if line and not line.startswith("#") and "==" in line),
                  key=str.lower)
    text = HEADER.format(date=datetime.date.today().isoformat(), python=version,
                         machine=platform.machine()) + "\n".join(pins) + "\n"
    partial = out.with_name(out.name + ".partial")
    partial.write_text(text)
    os.replace(partial, out)  # never a half-written lock
    print(f"wrote {out}: {len(pins)} packages pinned")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
