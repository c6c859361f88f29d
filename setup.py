"""Carry the top-level ``urdf/`` folder inside the wheel (as ``uwrctl_pin/urdf``).

Everything else is declared in pyproject.toml. The bundled URDFs live at the repository's
top level (where a user finds them and drops their own); a wheel has no top level, so the
build copies them into the package, where ``uwrctl_pin.legs.robots.urdf_folder`` looks
when there is no ``urdf/`` beside the package.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py


class BuildPyWithURDF(build_py):
    """build_py, then the top-level urdf/ files into the built package."""

    def run(self):
        super().run()
        source = Path(__file__).parent / "urdf"
        target = Path(self.build_lib) / "uwrctl_pin" / "urdf"
        target.mkdir(parents=True, exist_ok=True)
        for path in sorted(source.iterdir()):
            if path.suffix in (".urdf", ".md"):
                shutil.copy2(path, target / path.name)


setup(cmdclass={"build_py": BuildPyWithURDF})
