"""``uwrctl demo`` (what ``make demo`` runs, one of the README's two commands) runs through.

Every step of it (the paper's runs, Table 2, crab-walk, the water, the crab robot's walk)
writes what it says it writes; the HTML replays are left out (the viewer's own tests cover
them) to keep this a few seconds per step.
"""

from __future__ import annotations

import json

from uwrctl_pin.cli import main


def test_demo_runs_every_step_and_writes_its_outputs(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path), "--quiet", "--no-html"]) == 0
    printed = capsys.readouterr().out
    assert "figures:" in printed and "crab-robot-rough" in printed
    for folder in ("paper-4.1-nonsingular", "paper-4.1-integral", "crab-walk-integral",
                   "paper-4.3-water-nonsingular", "crab-robot-rough"):
        assert (tmp_path / folder).is_dir(), folder
    assert (tmp_path / "paper-4.3" / "table2.md").is_file()
    walk = json.loads((tmp_path / "crab-robot-rough" / "metrics.json").read_text())
    assert walk["engine"] == "compiled" and walk["distance"] > 0
