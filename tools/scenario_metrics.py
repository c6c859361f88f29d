"""Every bundled scenario's metrics as JSON, for comparing two versions bit for bit.

    python tools/scenario_metrics.py --duration 2 --out before.json   # on one version
    python tools/scenario_metrics.py --duration 2 --out after.json    # on another
    python tools/scenario_metrics.py --compare before.json after.json

Uses only the top-level API (``run_scenario``, ``scenario_names``), which every version
since 0.1 offers, so the same script runs on both sides of a layout change.
"""

from __future__ import annotations

import argparse
import json
import math
import sys


def _clean(value):
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    return value


def measure(duration: float) -> dict:
    import uwrctl_pin as u

    out = {}
    for name in u.scenario_names():
        for controller in ("nonsingular", "integral", "asmc", "aftsmc"):
            result = u.run_scenario(name, controller=controller, duration=duration)
            metrics = {k: v for k, v in result.metrics.items()
                       if k not in ("wall_time", "time_per_step")}
            out[f"{name}/{controller}"] = _clean(metrics)
    return out


def compare(before: dict, after: dict) -> list[str]:
    differences = []
    for key in sorted(set(before) | set(after)):
        if before.get(key) != after.get(key):
            differences.append(f"{key}: {before.get(key)} != {after.get(key)}")
    return differences


def main() -> int:
    parser = argparse.ArgumentParser(prog="python tools/scenario_metrics.py")
    parser.add_argument("--duration", type=float, default=2.0)
    parser.add_argument("--out")
    parser.add_argument("--compare", nargs=2, metavar=("BEFORE", "AFTER"))
    args = parser.parse_args()
    if args.compare:
        with open(args.compare[0]) as a, open(args.compare[1]) as b:
            differences = compare(json.load(a), json.load(b))
        print("\n".join(differences) or "identical")
        return 1 if differences else 0
    data = measure(args.duration)
    text = json.dumps(data, indent=1, sort_keys=True)
    if args.out:
        with open(args.out, "w") as handle:
            handle.write(text + "\n")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
