"""The core works without the extras, and each extra's absence is one line naming it.

Each case runs in a fresh interpreter whose imports of the extras' modules fail, as on a
``pip install uwrctl_pin`` without extras (an import blocker on ``sys.meta_path``).
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

from uwrctl_pin.extras import EXTRA_MODULES

BLOCKED = sorted({m for modules in EXTRA_MODULES.values() for m in modules})

BLOCKER = textwrap.dedent(f"""
    import sys
    class _Blocker:
        blocked = {BLOCKED!r}
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in self.blocked:
                raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
            return None
    sys.meta_path.insert(0, _Blocker())
    for name in list(sys.modules):
        if name.split(".")[0] in _Blocker.blocked:
            del sys.modules[name]
""")


def _run(code: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", BLOCKER + textwrap.dedent(code)], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


def test_controllers_and_the_pinocchio_plant_run_on_the_core(tmp_path):
    result = _run("""
        import json, sys
        import numpy as np
        import uwrctl_pin as u
        leg = u.paper_leg()
        out = {}
        for name in ("nonsingular", "integral", "asmc", "aftsmc"):
            r = u.run_scenario("paper-4.1", controller=name, duration=0.5)
            out[name] = r.metrics["completed"]
        out["loaded"] = sorted(m.split(".")[0] for m in sys.modules
                               if m.split(".")[0] in BLOCKED)
        print(json.dumps(out))
    """.replace("BLOCKED", repr(BLOCKED)), tmp_path)
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout.strip().splitlines()[-1])
    assert out.pop("loaded") == []
    assert all(out.values()), out


def test_uwrctl_run_paper_4_1_on_the_core(tmp_path):
    result = _run(f"""
        import sys
        from uwrctl_pin.cli import main
        sys.exit(main(["run", "paper-4.1", "--duration", "0.5", "--quiet",
                       "--out", {str(tmp_path / "run")!r}]))
    """, tmp_path)
    assert result.returncode == 0, result.stderr
    assert "completed" in result.stdout
    assert "uwrctl_pin[plots]" in result.stdout  # the figures' note, not an error
    manifest = json.loads((tmp_path / "run" / "manifest.json").read_text())
    assert "uwrctl_pin[plots]" in manifest["figures"]
    assert (tmp_path / "run" / "metrics.json").is_file()
    assert not list((tmp_path / "run").glob("*.png"))


@pytest.mark.parametrize("argv, extra", [
    (["sweep", "docs/sweeps/robustness-paper.toml", "--out", "OUT"], "sweep"),
    (["tune", "paper-4.1", "--trials", "2", "--out", "OUT"], "tune"),
    (["run", "paper-4.1", "--duration", "0.1", "--plant", "mujoco", "--out", "OUT"], "mujoco"),
])
def test_a_missing_extra_is_one_line_naming_it(tmp_path, argv, extra):
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    argv = [str(repo / a) if a.startswith("docs/") else a for a in argv]
    argv = [str(tmp_path / "out") if a == "OUT" else a for a in argv]
    result = _run(f"""
        import sys
        from uwrctl_pin.cli import main
        sys.exit(main({argv!r}))
    """, tmp_path)
    assert result.returncode == 2, result.stdout + result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("uwrctl: error:") and f"uwrctl_pin[{extra}]" in lines[0]
    assert not (tmp_path / "out").exists()
