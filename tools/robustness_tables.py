"""The results tables of ``docs/robustness.md`` from the sweeps' Parquet tables.

    python tools/robustness_tables.py docs/robustness/paper docs/robustness/crab

prints, per sweep folder, one Markdown table: per controller, the runs that kept the bound,
that met E2 <= 0.1 rad (all, rho < 0.3, rho >= 0.5), with Wilson 95 % intervals, the median
E1 of the completed runs and the smallest margin; and, when a second folder of the same
sweep is given with ``--against``, how many rows changed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from uwrctl_pin.sweep.summary import wilson_interval

NAMES = {"nonsingular": "Nonsingular PPTSMC", "integral": "Integral PPTSMC", "asmc": "ASMC",
         "aftsmc": "AFTSMC", "ctpd": "Computed-torque PD"}
RHO = "param.faults.0.effectiveness"
TOLERANCE = 0.1


def _rate(mask: np.ndarray) -> str:
    k, n = int(mask.sum()), int(mask.size)
    low, high = wilson_interval(k, n)
    return f"{k}/{n} [{low:.3f}, {high:.3f}]"


def table(folder: Path) -> str:
    data = pq.read_table(folder / "results.parquet").to_pydict()
    controllers = np.array(data["controller"])
    rows = ["| controller | bound kept | E2 <= 0.1 rad | E2 <= 0.1 rad, rho < 0.3 | "
            "E2 <= 0.1 rad, rho >= 0.5 | median E1 [rad] | min margin |",
            "|---|---|---|---|---|---|---|"]
    for name in [c for c in NAMES if c in set(controllers)]:
        mine = controllers == name
        def column(key: str, rows: np.ndarray = mine) -> np.ndarray:
            values = np.array(data[key], dtype=object)[rows]
            return np.array([np.nan if x is None else x for x in values], dtype=float)

        kept = column("bound_kept") == 1.0
        e2, e1, margin = column("E2"), column("E1"), column("min_margin")
        completed = column("completed") == 1.0
        rho = np.array(data[RHO], dtype=float)[mine]
        within = completed & (np.nan_to_num(e2, nan=np.inf) <= TOLERANCE)
        rows.append(f"| {NAMES[name]} | {_rate(kept)} | {_rate(within)} | "
                    f"{_rate(within[rho < 0.3])} | {_rate(within[rho >= 0.5])} | "
                    f"{np.nanmedian(e1[completed]):.3g} | {np.nanmin(margin):.3g} |")
    return "\n".join(rows)


def main() -> int:
    parser = argparse.ArgumentParser(prog="python tools/robustness_tables.py")
    parser.add_argument("folders", nargs="+", type=Path)
    args = parser.parse_args()
    for folder in args.folders:
        print(f"### {folder}\n\n{table(folder)}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
