"""How a timed run's LKH set-up is chosen: the richest candidate set whose predicted cost fits.

LKH's set-up is its candidate set, and its default (an ascent) costs about n^2 times a large
constant on the Noon-Bean ATSP of n vertices (2n nodes to LKH): measured with one trial on
a loaded 2-core machine, the ascent took 0.10 s at n = 100, 2.6 s at n = 443 and about 6 s at
n = 1000, alpha-nearness without the ascent (SUBGRADIENT = NO) 0.02 s, 0.19 s and 0.44-1.3 s,
and nearest neighbours 0.003 s, 0.07 s and 0.13-0.28 s.  So at 1 s per 20 clusters the
ascent fits up to a few hundred vertices and nothing but the cheaper sets fits at 1,000.

Each set-up's time to LKH's first tour is predicted as ``factor * rate * n^2``, ``rate``
being the machine's (learnt from the solves so far, in units of the set-up without ascent);
a set-up is taken if that is at most its ``share`` of the time left, the richest first.
The rate is learnt mostly on small solves (the warm-up's, at 100 and 200 vertices), where it
came out up to 3 times the rate at 1,000, so the cheapest set-up is tried while its first
tour is predicted within twice the time left: a try that fails loses only the wait, as the
insertion tour stays the answer.  A user who sets the ascent or the candidate set gets that
set-up alone, if it fits at all.

The cheaper sets start LKH from the insertion tour expanded into the ATSP
(:meth:`solvers.lkh.transform.NoonBean.structured`), since a first trial from scratch on
them left the clusters broken.  Under a time limit that beat LKH's ascent wherever both
fit: with alpha without ascent from the insertion tour, tours cost 0.931-0.997 of the
ascent's on n200-m40 0-3 at 2 s, 0.958-1.000 on 0-2 at 8 s, 0.988-1.000 on n100-m20 0-4 at
1 s, the same on n50-m10 0-3 at 0.5 s (seed 0, loaded 2-core machine); at 1,000 vertices
and 200 trials it was 1.75% above the best known, a short ascent 2.13%.  So the ascent (and
the tours of before) is kept only where it costs at most 5% of the time.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

# What a user sets to choose the candidate set themselves.
CANDIDATE_KEYWORDS = frozenset({"ASCENT_CANDIDATES", "INITIAL_PERIOD", "SUBGRADIENT", "CANDIDATE_SET_TYPE"})


@dataclass(frozen=True)
class Setup:
    """One way to build LKH's candidate set: its parameters on top of the timed ones."""

    name: str
    params: Mapping[str, Any] = field(default_factory=dict)
    factor: float = 1.0  # first-tour time per n^2, relative to alpha without ascent
    share: float = 1.0  # the most of the time left its predicted first tour may take
    initial_tour: bool = False  # start LKH from the expanded insertion tour

    def predict(self, n: int, rate: float) -> float:
        """Predicted seconds from sending the problem to LKH's first tour."""
        return self.factor * rate * n * n


# Richest first.  Factors from the measurements above (the ascent's grows with n: 5 at
# n = 100, 13 at 443 and 1,000).
LADDER = (
    Setup("ascent", {}, factor=10.0, share=0.05),
    Setup("alpha without ascent", {"SUBGRADIENT": "NO"}, factor=1.0, share=0.5, initial_tour=True),
    Setup(
        "nearest neighbours",
        {"SUBGRADIENT": "NO", "CANDIDATE_SET_TYPE": "NEAREST-NEIGHBOR"},
        factor=0.3,
        share=2.0,
        initial_tour=True,
    ),
)
USERS = Setup("the user's", {}, factor=10.0, share=1.0)


def choose_setup(n: int, seconds: float, rate: float, user: Mapping[str, Any] | None = None) -> Setup | None:
    """The set-up for ``seconds`` left to LKH on ``n`` vertices at ``rate`` seconds per n^2,
    or None if not even the cheapest's first tour would come in time."""
    ladder = (USERS,) if CANDIDATE_KEYWORDS & set(user or {}) else LADDER
    for setup in ladder:
        if setup.predict(n, rate) <= setup.share * seconds:
            return setup
    return None
