"""Benchmarks behind ``uwrctl bench``: the measured tables of ``docs/performance.md``.

* :mod:`.suite`: Pinocchio terms, controller ticks, closed-loop steps;
* :mod:`.water`: the water plant's step against the dry one.
"""
