"""The wheel built from the repository works when installed outside the repository.

The wheel goes into a fresh virtual environment with ``pip install --no-deps``. The runtime
dependencies (Pinocchio, example-robot-data, ...) are borrowed from the current environment
through a ``.pth`` file listing its site-packages folders as plain paths, so that its
``__editable__`` finder for uwrctl_pin is never run: the import must come from the wheel.
"""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import site
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
#: What the wheel is built from (the rest of the repo plays no part in it).
SOURCES = ("pyproject.toml", "setup.py", "MANIFEST.in", "README.md", "LICENSE", "uwrctl_pin",
           "urdf")
CMEEL_SITELIB = Path("cmeel.prefix", "lib", f"python{sys.version_info[0]}.{sys.version_info[1]}",
                     "site-packages")
NETWORK_HINTS = (
    "Could not find a version",
    "No matching distribution",
    "Failed to establish a new connection",
    "Temporary failure in name resolution",
    "Network is unreachable",
    "ConnectTimeout",
    "ReadTimeout",
)


def _run(command: list[str], cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    return subprocess.run(
        [str(c) for c in command], cwd=cwd, env=env, capture_output=True, text=True,
        timeout=timeout, check=False,
    )


def _copy_sources(destination: Path) -> Path:
    destination.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info", "build", "dist")
    for name in SOURCES:
        source = REPO / name
        if source.is_dir():
            shutil.copytree(source, destination / name, ignore=ignore)
        elif source.is_file():
            shutil.copy2(source, destination / name)
    return destination


def _build_wheel(tmp: Path) -> Path:
    """Build the wheel from a copy of the sources (the repo itself is left untouched)."""
    src = _copy_sources(tmp / "src")
    dist = tmp / "dist"
    attempts = []
    if importlib.util.find_spec("build") is not None:
        attempts.append([sys.executable, "-m", "build", "--wheel", "--outdir", dist, src])
    # offline fallback: the current environment's own setuptools, no isolated download
    attempts.append([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                     "--wheel-dir", dist, src])
    logs = []
    for command in attempts:
        result = _run(command, cwd=tmp, timeout=300)
        wheels = sorted(dist.glob("uwrctl_pin-*.whl"))
        if result.returncode == 0 and wheels:
            return wheels[-1]
        logs.append(f"$ {' '.join(map(str, command))}\n{result.stdout[-3000:]}"
                    f"{result.stderr[-3000:]}")
    log = "\n".join(logs)
    if any(hint in log for hint in NETWORK_HINTS):
        pytest.skip("cannot build the wheel offline: the isolated build needs setuptools from "
                    "the package index, and the current environment cannot build without it")
    pytest.fail(f"building the wheel failed:\n{log}")


def _dependency_paths() -> list[str]:
    """List the current environment's site-packages folders and their cmeel sitelibs."""
    folders = [*site.getsitepackages(), sysconfig.get_paths()["purelib"],
               sysconfig.get_paths()["platlib"]]
    paths: list[str] = []
    for folder in folders:
        for path in (Path(folder), Path(folder) / CMEEL_SITELIB):
            if path.is_dir() and str(path) not in paths:
                paths.append(str(path))
    return paths


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> dict:
    """Build the wheel, install it in a fresh venv; return the paths involved."""
    tmp = tmp_path_factory.mktemp("wheel")
    wheel = _build_wheel(tmp)
    venv = tmp / "venv"
    result = _run([sys.executable, "-m", "venv", "--without-pip", venv], cwd=tmp)
    assert result.returncode == 0, result.stderr
    python = venv / "bin" / "python"
    result = _run([sys.executable, "-m", "pip", "--python", python, "install", "--no-deps",
                   "--no-index", wheel], cwd=tmp)
    assert result.returncode == 0, result.stdout + result.stderr
    purelib = _run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                   cwd=tmp).stdout.strip()
    assert Path(purelib).is_dir(), purelib
    paths = _dependency_paths()
    # plain path lines only: no "import" line, so the old env's .pth files are not executed
    assert not any(line.startswith("import") for line in paths)
    (Path(purelib) / "_uwrctl_test_dependencies.pth").write_text("\n".join(paths) + "\n")
    elsewhere = tmp / "elsewhere"
    elsewhere.mkdir()
    return {"wheel": wheel, "venv": venv, "python": python, "cwd": elsewhere}


def test_wheel_contents(installed):
    """Every module and data file of the sources is in the wheel, and nothing from tests."""
    names = set(zipfile.ZipFile(installed["wheel"]).namelist())
    expected = {f"uwrctl_pin/{p.relative_to(REPO / 'uwrctl_pin').as_posix()}"
                for p in (REPO / "uwrctl_pin").rglob("*")
                if p.is_file() and p.suffix in (".py", ".toml", ".urdf", ".typed")
                and "__pycache__" not in p.parts}
    # the top-level urdf/ folder travels inside the wheel as uwrctl_pin/urdf/ (setup.py)
    expected |= {f"uwrctl_pin/urdf/{p.name}" for p in (REPO / "urdf").glob("*.urdf")}
    assert "uwrctl_pin/urdf/uwr_leg_2link.urdf" in expected
    assert "uwrctl_pin/py.typed" in expected
    missing = sorted(expected - names)
    assert not missing, f"not packaged (add to pyproject's packages/package-data): {missing}"
    assert not any(n.startswith(("tests/", "benchmarks/", "docs/")) for n in names)
    entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    assert "uwrctl = uwrctl_pin.cli:main" in zipfile.ZipFile(installed["wheel"]).read(
        entry_points).decode()


PROBE = """
import json, sys
import uwrctl_pin
leg = uwrctl_pin.paper_leg()
three = uwrctl_pin.legs.bundled_urdf("uwr_leg_3link")
print(json.dumps({
    "file": uwrctl_pin.__file__,
    "prefix": sys.prefix,
    "p": leg.p,
    "total_mass": leg.total_mass,
    "source": leg.source,
    "three_link": str(three),
    "three_link_exists": three.is_file(),
    "three_link_p": uwrctl_pin.bundled_leg("uwr_leg_3link").p,
    "bundled": {name: uwrctl_pin.bundled_leg(name).p
                for name in uwrctl_pin.legs.robots.bundled_urdfs()},
    "robots": {name: uwrctl_pin.robot.load_robot(
                   uwrctl_pin.robot.bundled_robot_urdf(name)).model.nv - 6
               for name in uwrctl_pin.robot.bundled_robots()},
    "editable_finder": any("__editable__" in repr(f) for f in sys.meta_path),
}))
"""


def test_import_comes_from_the_wheel(installed):
    """Outside the repo, uwrctl_pin is the wheel's copy and the paper leg loads from it."""
    result = _run([installed["python"], "-c", PROBE], cwd=installed["cwd"])
    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout.strip().splitlines()[-1])
    venv = installed["venv"].resolve()
    assert Path(info["prefix"]).resolve() == venv
    assert Path(info["file"]).resolve().is_relative_to(venv), info["file"]
    assert not Path(info["file"]).resolve().is_relative_to(REPO)
    assert not info["editable_finder"]
    assert info["p"] == 2
    assert info["total_mass"] == pytest.approx(3.16)
    assert Path(info["source"]).resolve().is_relative_to(venv)
    assert info["three_link_exists"]
    assert Path(info["three_link"]).resolve().is_relative_to(venv)
    assert info["three_link_p"] == 3
    assert set(info["bundled"]) == {p.stem for p in (REPO / "urdf").glob("*.urdf")
                                    if not p.stem.endswith("_robot")}
    assert info["robots"] == {"crab_robot": 18}


def test_console_script(installed):
    """The wheel's ``uwrctl`` script works and reports errors in one line."""
    script = installed["venv"] / "bin" / "uwrctl"
    assert script.is_file()
    result = _run([script, "info", "paper"], cwd=installed["cwd"])
    assert result.returncode == 0, result.stderr
    assert "total mass moved by the leg: 3.16 kg" in result.stdout
    assert str(installed["venv"].resolve()) in result.stdout  # the wheel's URDF
    bad = _run([script, "info", "missing.urdf"], cwd=installed["cwd"])
    assert bad.returncode == 2
    assert bad.stderr.count("\n") == 1 and bad.stderr.startswith("uwrctl: error:")
