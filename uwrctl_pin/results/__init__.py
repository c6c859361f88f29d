"""Results: run folders (arrays, metrics, manifest, Table 2) and their figures.

* :mod:`.folders`: one run or comparison written to a folder, read back;
* :mod:`.figures`: the paper's figures of a run (matplotlib ``Figure`` objects, extra
  ``[plots]``), with :mod:`.water_figures` and :mod:`.walking_figures` for those runs;
* :mod:`.bag`: a run's or a walk's ROS 2 bag (MCAP, extra ``[bag]``).

Imports scenario and below. See ``docs/design.md``.
"""
