"""Results: run folders (arrays, metrics, manifest, Table 2) and their figures.

* :mod:`.folders`: one run or comparison written to a folder, read back;
* :mod:`.figures`: the paper's figures of a run (matplotlib ``Figure`` objects, extra
  ``[plots]``), with :mod:`.water_figures` and :mod:`.walking_figures` for those runs.

Imports scenario and below. See ``docs/design.md``.
"""
