"""Monte Carlo sweeps on Dask (extra ``[sweep]``): spec, runner, store, summary.

* :mod:`.spec`: the sweep file (grids, distributions, the fingerprint);
* :mod:`.runner`: runs on a Dask cluster, resumable;
* :mod:`.store`: the Parquet table of rows and its parts;
* :mod:`.summary`: success rates with Wilson intervals, tables and figures.

See ``docs/sweeps.md`` and ``docs/design.md``.
"""
