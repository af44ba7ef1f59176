"""The bounds of a run's parameters, in one place: the command line, sweep files, budgets and
evaluated tours' times all check against these.  (Imports nothing: the parser loads fast.)"""

from __future__ import annotations

MAX_SECONDS = 1e6  # about 11.6 days: any longer limit is a typo (and overflows timers)
MAX_COUNT = 2**63 - 1  # SQLite's INTEGER: a work limit or a seed must fit in a row
MAX_WORKERS = 1024
