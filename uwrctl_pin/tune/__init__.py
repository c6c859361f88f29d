"""Gain tuning on Optuna (extra ``[tune]``): space, objective, study, report, gains files.

* :mod:`.space`: the search space from each controller's gains;
* :mod:`.objective`: cost and constraints of a trial;
* :mod:`.study`: the persistent study (resume, workers);
* :mod:`.report`: what a study found;
* :mod:`.gains`: ``gains.toml`` read and written (core: no Optuna needed to use tuned gains).

See ``docs/tuning.md`` and ``docs/design.md``.
"""
