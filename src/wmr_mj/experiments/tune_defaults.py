"""The tuning settings the ``tune`` command's parser shows: no import beyond this module.

Building ``wmr-mj``'s parser (``--help``, ``list``, every command) reads these; the tuning
itself (:mod:`.tune`, :mod:`.study`) imports numpy, SciPy and Optuna, which only ``tune``
needs.
"""

from __future__ import annotations

SAMPLERS = ("tpe", "cmaes", "random")
"""Optuna samplers ``--sampler`` can name."""
GENERATION = 8
"""Trials asked at once (one engine job); fixed by the command, never by the workers."""
JUDGE_MEMBERS = 16
"""Judging members a scenario by default (the ``ci`` suite's ensemble)."""
