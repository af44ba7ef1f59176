"""Times the harness did not measure: those declared with tours made elsewhere
(``gtspbench evaluate``).  Such a run records how its times were obtained under the key
:data:`TIMING_KEY` of its ``environment`` JSON; a measured run has no such key.  Tables mark
these rows, because a declared time comes from another machine and another clock and is
not comparable with the harness's own measurements.
"""

from __future__ import annotations

import pandas as pd

from gtspbench.store import decoded_mapping

TIMING_KEY = "timing"
PER_INSTANCE = "declared per instance, not measured"
BATCH_SPREAD = "declared batch total, spread evenly over the tours, not measured"
NOT_GIVEN = "not given"
_MARKER = f'"{TIMING_KEY}": '  # how json.dumps writes the key: found without parsing every row


def declared(runs: pd.DataFrame) -> pd.Series:
    """Per run: whether its times were declared (or not given) rather than measured."""
    if "environment" not in runs:
        return pd.Series(False, index=runs.index)
    return runs["environment"].fillna("").astype(str).str.contains(_MARKER, regex=False)


def timing_of(environment: object) -> str:
    """How a run's times were obtained: one of the declared kinds, or ``measured``."""
    try:
        return str(decoded_mapping(environment)[TIMING_KEY])
    except KeyError:
        return "measured"
