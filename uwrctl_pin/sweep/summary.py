"""The summary of a sweep: bound-kept rates with Wilson intervals, quantiles, worst runs.

``summary.md`` holds, per controller: the runs by status, the bound-kept rate (a run keeps
the bound when it completes with ``|e_i(t)| < a_i(t)`` at every sample) with its Wilson 95 %
score interval, quantiles of E1 and of max |tau| over the runs that completed, and the worst
runs (smallest margin to the bound) with their ids; then the bound-kept rate against each
swept parameter in bins (``kept_<parameter>.png``) and the distributions of E1 and max |tau|
(``quantiles.png``). Rejected runs (a plant left unphysical) and errors are counted, not
rated.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from ..files import atomic_write_text
from .spec import SweepSpec
from .store import param_column

__all__ = ["wilson_interval", "rate_table", "binned_rates", "write_summary"]

#: Quantiles reported for E1 and max |tau|.
QUANTILES = (0.05, 0.5, 0.95, 1.0)
#: Bins of a numeric parameter in the rate-against-parameter plots.
BINS = 8
#: Worst runs listed per controller.
WORST = 5
_RATED = ("completed", "tracking_lost")


def wilson_interval(kept: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion kept / n (95 % for the default z).

    ``(p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)``; (0, 1) when n = 0.
    """
    if n == 0:
        return 0.0, 1.0
    p = kept / n
    denominator = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denominator
    return max(0.0, centre - half), min(1.0, centre + half)


def _column(table: pa.Table, name: str) -> np.ndarray:
    values = table.column(name).to_pylist()
    if table.schema.field(name).type in (pa.float64(), pa.int64()):
        return np.array([np.nan if v is None else v for v in values], dtype=float)
    return np.array(values, dtype=object)


def _within(table: pa.Table, tolerance: float | None) -> np.ndarray:
    """Completed runs with E2 <= tolerance (all False without a tolerance)."""
    if tolerance is None:
        return np.zeros(table.num_rows, dtype=bool)
    e2 = _column(table, "E2")
    done = _column(table, "status") == "completed"
    return done & np.isfinite(e2) & (np.nan_to_num(e2, nan=np.inf) <= tolerance)


def rate_table(table: pa.Table, tolerance: float | None = None) -> list[dict[str, Any]]:
    """Per controller: counts by status, bound-kept rate and Wilson interval, quantiles.

    With a tolerance [rad], also the rate of completed runs with E2 <= tolerance.
    """
    controllers = list(dict.fromkeys(table.column("controller").to_pylist()))
    status = _column(table, "status")
    kept = np.array([bool(v) for v in table.column("bound_kept").to_pylist()])
    e1, tau = _column(table, "E1"), _column(table, "max_abs_tau")
    names = _column(table, "controller")
    within = _within(table, tolerance)
    rows = []
    for name in controllers:
        mine = names == name
        rated = mine & np.isin(status, _RATED)
        n, k = int(rated.sum()), int((kept & rated).sum())
        low, high = wilson_interval(k, n)
        done = mine & (status == "completed")
        rows.append({
            "controller": name, "runs": int(mine.sum()), "rated": n, "kept": k,
            "rate": k / n if n else float("nan"), "low": low, "high": high,
            **{s: int((mine & (status == s)).sum())
               for s in ("completed", "tracking_lost", "rejected", "error")},
            "E1": _quantiles(e1[done]), "max_abs_tau": _quantiles(tau[done]),
            "within": int((within & rated).sum()),
            "within_interval": wilson_interval(int((within & rated).sum()), n),
        })
    return rows


def _quantiles(values: np.ndarray) -> list[float]:
    values = values[np.isfinite(values)]
    if not len(values):
        return [float("nan")] * len(QUANTILES)
    return [float(np.quantile(values, q)) for q in QUANTILES]


def binned_rates(table: pa.Table, path: str, bins: int = BINS,
                 tolerance: float | None = None) -> dict[str, Any]:
    """Bound-kept rate per controller in bins of one swept parameter.

    Numeric parameters with more than ``bins`` distinct values get ``bins`` equal-width
    bins over the sampled range; others one bin per value.

    Returns:
        ``{"labels": [...], "centres": [...] or None, "rates": {controller: [(k, n), ...]},
        "within": {controller: [(k, n), ...]}, "E1": {controller: [median, ...]}}``.
    """
    values = _column(table, param_column(path))
    status = _column(table, "status")
    kept = np.array([bool(v) for v in table.column("bound_kept").to_pylist()])
    names = _column(table, "controller")
    rated = np.isin(status, _RATED)
    numeric = values.dtype == float
    distinct = sorted({v for v in values[rated]}, key=str) if not numeric \
        else sorted(set(values[rated & np.isfinite(values)].tolist()))
    if numeric and len(distinct) > bins:
        edges = np.linspace(min(distinct), max(distinct), bins + 1)
        index = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, bins - 1)
        labels = [f"[{a:.3g}, {b:.3g})" for a, b in zip(edges[:-1], edges[1:], strict=True)]
        centres: list[float] | None = list(0.5 * (edges[:-1] + edges[1:]))
    else:
        lookup = {v: i for i, v in enumerate(distinct)}
        index = np.array([lookup.get(v, -1) for v in values])
        labels = [f"{v:.4g}" if isinstance(v, float) else str(v) for v in distinct]
        centres = [float(v) for v in distinct] if numeric else None
    within = _within(table, tolerance)
    e1 = _column(table, "E1")
    done = status == "completed"
    rates, tolerated, medians = {}, {}, {}
    for name in dict.fromkeys(names.tolist()):
        mine = rated & (names == name)
        rates[name] = [(int((kept & mine & (index == b)).sum()), int((mine & (index == b)).sum()))
                       for b in range(len(labels))]
        tolerated[name] = [(int((within & mine & (index == b)).sum()),
                            int((mine & (index == b)).sum())) for b in range(len(labels))]
        medians[name] = [float(np.median(e1[sel])) if (sel := mine & done & (index == b)
                                                       & np.isfinite(e1)).any() else np.nan
                         for b in range(len(labels))]
    return {"labels": labels, "centres": centres, "rates": rates, "within": tolerated,
            "E1": medians}


def _slug(path: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in path).strip("_")


def _log_scale(ax: Any, values: Any) -> None:
    """A log y axis when there is a positive value to show (none: every run failed)."""
    values = np.asarray(values, dtype=float)
    if np.any(np.isfinite(values) & (values > 0)):
        ax.set_yscale("log")
    else:
        ax.text(0.5, 0.5, "no completed run", transform=ax.transAxes, ha="center",
                va="center", fontsize=9, color="0.4")


def _figures(table: pa.Table, spec: SweepSpec, out: Path, rates: list[dict]) -> dict[str, Path]:
    from matplotlib.figure import Figure

    from ..results.figure_file import save_figure

    paths: dict[str, Path] = {}
    for path in spec.parameters:
        binned = binned_rates(table, path, tolerance=spec.tolerance)
        fig = Figure(figsize=(10, 4.2), layout="constrained")
        ax, ax_e1 = fig.subplots(1, 2)
        x = binned["centres"] or list(range(len(binned["labels"])))
        for i, (name, counts) in enumerate(binned["rates"].items()):
            colour = f"C{i}"
            for series, style in ((counts, "-"), (binned["within"][name], ":")):
                if style == ":" and spec.tolerance is None:
                    continue
                k = np.array([c[0] for c in series], dtype=float)
                n = np.array([c[1] for c in series], dtype=float)
                with np.errstate(invalid="ignore", divide="ignore"):
                    rate = k / n
                # reshape: a parameter with no rated run has no bins (an empty 0 x 2 array)
                bounds = np.array([wilson_interval(int(a), int(b)) for a, b in series],
                                  dtype=float).reshape(-1, 2)
                # Wilson bounds bracket the rate; clip the rounding below 0
                yerr = np.clip([rate - bounds[:, 0], bounds[:, 1] - rate], 0.0, None)
                ax.errorbar(x, rate, yerr=np.nan_to_num(yerr),
                            marker="o", capsize=3, color=colour, linestyle=style,
                            label=name if style == "-" else f"{name}: E2 <= {spec.tolerance:g}")
            ax_e1.plot(x, binned["E1"][name], marker="o", color=colour, label=name)
        for axis in (ax, ax_e1):
            if binned["centres"] is None:
                axis.set_xticks(x, binned["labels"])
            axis.set_xlabel(path)
            axis.grid(alpha=0.3)
        ax.set_ylabel("rate (Wilson 95 %)")
        ax.set_ylim(-0.03, 1.03)
        fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=4,
                   fontsize=7)
        ax.set_title(f"{spec.name}: bound kept (solid) vs {path}", fontsize=9)
        ax_e1.set_ylabel("median E1 of completed runs [rad]")
        _log_scale(ax_e1, [v for m in binned["E1"].values() for v in m])
        ax_e1.set_title("median E1", fontsize=9)
        paths[f"kept:{path}"] = save_figure(fig, out / f"kept_{_slug(path)}.png")
    status = _column(table, "status")
    names = _column(table, "controller")
    fig = Figure(figsize=(9, 3.6))
    axes = fig.subplots(1, 2)
    for ax, column, label in ((axes[0], "E1", "E1 [rad]"),
                              (axes[1], "max_abs_tau", "max |tau| [N m]")):
        values = _column(table, column)
        data = [values[(names == r["controller"]) & (status == "completed")
                       & np.isfinite(values)] for r in rates]
        ax.boxplot([d if len(d) else [np.nan] for d in data], whis=(5, 95), showfliers=False)
        ax.set_xticks(range(1, len(rates) + 1), [r["controller"] for r in rates])
        ax.set_ylabel(label)
        _log_scale(ax, np.concatenate(data) if data else [])
        ax.grid(alpha=0.3)
    fig.suptitle(f"{spec.name}: completed runs (box: quartiles, whiskers: 5-95 %)", fontsize=9)
    paths["quantiles"] = save_figure(fig, out / "quantiles.png")
    return paths


def _fmt(value: float) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.4g}"


def write_summary(table: pa.Table, spec: SweepSpec, out: str | os.PathLike) -> dict[str, Path]:
    """Write ``summary.md`` and its PNGs into ``out``; returns their paths."""
    out = Path(out)
    rates = rate_table(table, spec.tolerance)
    paths = _figures(table, spec, out, rates)
    q = " / ".join(f"q{int(100 * x)}" if x < 1 else "max" for x in QUANTILES)
    lines = [f"# Sweep {spec.name}", "",
             f"Base scenario `{spec.scenario}`, {spec.n_runs} runs ({spec.n_samples} samples x "
             f"{len(spec.controllers)} controllers), root seed {spec.seed}; "
             f"{table.num_rows} rows in `results.parquet`"
             + ("." if table.num_rows == spec.n_runs else
                " (a partial sweep: run the same command again to complete it)."), ""]
    if spec.fixed:
        lines += ["Fixed: " + ", ".join(f"`{k} = {v}`" for k, v in spec.fixed.items()), ""]
    lines += ["Swept: " + ", ".join(f"`{p}` {d.to_table()}" for p, d in spec.parameters.items()),
              "", "## Bound kept", "",
              "A run keeps the bound when it completes with |e_i| < a_i(t) throughout; the rate "
              "is over completed and tracking-lost runs, with the Wilson 95 % interval.", "",
              "| controller | runs | kept / rated | rate | Wilson 95 % | tracking lost | "
              "rejected | error |", "|---|---|---|---|---|---|---|---|"]
    for r in rates:
        lines.append(f"| {r['controller']} | {r['runs']} | {r['kept']} / {r['rated']} | "
                     f"{_fmt(r['rate'])} | [{r['low']:.3f}, {r['high']:.3f}] | "
                     f"{r['tracking_lost']} | {r['rejected']} | {r['error']} |")
    if spec.tolerance is not None:
        lines += ["", f"Within tolerance (completed with E2 <= {spec.tolerance:g} rad, "
                  f"E2 = max ||e||_1 over the metrics window):", "",
                  "| controller | within / rated | Wilson 95 % |", "|---|---|---|"]
        lines += [f"| {r['controller']} | {r['within']} / {r['rated']} | "
                  f"[{r['within_interval'][0]:.3f}, {r['within_interval'][1]:.3f}] |"
                  for r in rates]
    redraws = int(np.nansum(_column(table, "resampled")))
    lines += ["", f"Unphysical perturbed inertias redrawn: {redraws} times; runs rejected "
              f"after {spec.max_resample} redraws: {sum(r['rejected'] for r in rates)}.", "",
              f"## E1 and max |tau| of the completed runs ({q})", "",
              "| controller | E1 [rad] | max abs tau [N m] |", "|---|---|---|"]
    for r in rates:
        lines.append(f"| {r['controller']} | {' / '.join(_fmt(v) for v in r['E1'])} | "
                     f"{' / '.join(_fmt(v) for v in r['max_abs_tau'])} |")
    lines += ["", "![E1 and max |tau|](quantiles.png)", "", "## Bound kept against each "
              "swept parameter", ""]
    for path in spec.parameters:
        binned = binned_rates(table, path, tolerance=spec.tolerance)
        lines += [f"### `{path}`", "", "bound kept k/n (rate), median E1 [rad]"
                  + (f", within {spec.tolerance:g} rad" if spec.tolerance else ""), "",
                  "| bin | " + " | ".join(binned["rates"]) + " |",
                  "|---" * (1 + len(binned["rates"])) + "|"]
        for b, label in enumerate(binned["labels"]):
            cells = []
            for c in binned["rates"]:
                k, n = binned["rates"][c][b]
                cell = f"{k}/{n}" + (f" ({k / n:.2f})" if n else "")
                cell += f", {_fmt(binned['E1'][c][b])}"
                if spec.tolerance is not None and n:
                    cell += f", {binned['within'][c][b][0] / n:.2f}"
                cells.append(cell)
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        lines += ["", f"![kept vs {path}](kept_{_slug(path)}.png)", ""]
    lines += ["## Worst runs", "",
              "Smallest relative margin to the bound (min over t and i of 1 - |e_i|/a_i) per "
              "controller; "
              "rerun one with `uwrctl sweep SPEC --rerun ID --out DIR`.", "",
              "| controller | run id | status | min margin | E1 | parameters |",
              "|---|---|---|---|---|---|"]
    rows = table.to_pylist()
    for r in rates:
        mine = [row for row in rows if row["controller"] == r["controller"]
                and row["status"] in _RATED]
        mine.sort(key=lambda row: (row["min_margin"] if row["min_margin"] is not None
                                   else -math.inf, row["run_id"]))
        for row in mine[:WORST]:
            params = ", ".join(f"{p} = {_fmt(v) if isinstance(v, float) else v}"
                               for p, v in ((p, row[param_column(p)]) for p in spec.parameters))
            lines.append(f"| {row['controller']} | {row['run_id']} | {row['status']} | "
                         f"{_fmt(row['min_margin'])} | {_fmt(row['E1'])} | {params} |")
    errors = [row for row in rows if row["status"] in ("error", "rejected")][:WORST]
    if errors:
        lines += ["", "## Errors and rejected runs (first few)", ""]
        lines += [f"- run {row['run_id']} ({row['controller']}, {row['status']}): "
                  f"{row['message']}" for row in errors]
    paths["summary"] = atomic_write_text(out / "summary.md", "\n".join(lines) + "\n")
    return paths
