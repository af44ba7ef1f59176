"""LKH parameters: presets, a user's raw parameters, and what the harness decides.

The presets follow GLKH's published settings for GTSPLIB (ASCENT_CANDIDATES = 500,
INITIAL_PERIOD = 1000, PRECISION = 10, one run) except MAX_CANDIDATES, which is 10 here, not
30: at 100 trials on ten of the hardest symmetric GTSPLIB instances (2 seeds each), 5
candidates reached the best stored cost in 6 of 20 runs, 10 in 16 and 30 in 20 at 3.3 times
the CPU time; at 2n trials, 10 candidates reached it in 141 of 144 runs (48 instances).
Under a time limit from 500 vertices it is 20 (:data:`TIMED_LARGE_N`).
MAX_TRIALS is given per vertex of the GTSP (``trials_per_vertex``; 2 is LKH's own default,
the dimension of the 2n-node problem it solves), with a floor (``min_trials``), so one
preset fits every size: trials are cheap on small instances, and 12brazil58 needed more
than 2n = 116 (stuck at +0.41% in 2 of 3 seeds at 116 trials, at the optimum in 6 of 6 at
500).

Under a time limit the ascent is LKH's own (ASCENT_CANDIDATES = 50, INITIAL_PERIOD =
DIMENSION / 2) unless the user sets it: GLKH's costs 5 to 10 times more (1.0 s against
0.11 s at n = 200), time the trials then lack.  At 0.05 s per cluster on instances 0-5
(``gtspbench run --family n150-m30 --family n200-m40 --family small --instances 0-5
--time-per-cluster 0.05 --solvers lkh,lkh:ascent_candidates=500:initial_period=1000``), mean
gap to the best stored cost with LKH's ascent and with GLKH's: n150-m30 0.00% and 0.34%,
n200-m40 1.62% and 1.93%, small 0.00% and 0.00%.  Where even LKH's ascent costs more than a
small share of the time, a cheaper candidate set replaces it (:mod:`solvers.lkh.timed_setup`).

The harness owns SEED (harness seed + 1: LKH reads 0 as "seed from the clock"), the time
limits (from the budget) and the file names; a work limit sets RUNS x MAX_TRIALS.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Any

from gtspbench.errors import ConfigError
from gtspbench.solver_api import Range

GLKH_ASCENT = {"ASCENT_CANDIDATES": 500, "INITIAL_PERIOD": 1000}
_GLKH = {**GLKH_ASCENT, "PRECISION": 10, "MAX_CANDIDATES": 10}
PRESETS: dict[str, dict[str, float]] = {
    "fast": {**_GLKH, "RUNS": 1, "trials_per_vertex": 0.25, "min_trials": 50},
    "default": {**_GLKH, "RUNS": 1, "trials_per_vertex": 2, "min_trials": 500},
    "best": {**_GLKH, "RUNS": 5, "POPULATION_SIZE": 5, "trials_per_vertex": 2, "min_trials": 500},
}
_SIZING = ("trials_per_vertex", "min_trials")  # preset keys that are not LKH parameters

# Keywords of an LKH-3 parameter file that a user may set (LKH checks their values).
USER_KEYWORDS = frozenset(
    [
        "ASCENT_CANDIDATES",
        "BACKBONE_TRIALS",
        "BACKTRACKING",
        "CANDIDATE_SET_TYPE",
        "EXCESS",
        "EXTRA_CANDIDATES",
        "EXTRA_CANDIDATE_SET_TYPE",
        "GAIN23",
        "GAIN_CRITERION",
        "INITIAL_PERIOD",
        "INITIAL_STEP_SIZE",
        "INITIAL_TOUR_ALGORITHM",
        "KICK_TYPE",
        "KICKS",
        "MAX_BREADTH",
        "MAX_CANDIDATES",
        "MAX_SWAPS",
        "MAX_TRIALS",
        "MOVE_TYPE",
        "NONSEQUENTIAL_MOVE_TYPE",
        "PATCHING_A",
        "PATCHING_C",
        "POPULATION_SIZE",
        "PRECISION",
        "RECOMBINATION",
        "RESTRICTED_SEARCH",
        "RUNS",
        "SUBGRADIENT",
        "SUBSEQUENT_MOVE_TYPE",
        "SUBSEQUENT_PATCHING",
    ]
)
# Set by the harness: the seed, the budget's time limit, the backend's files.
HARNESS_KEYWORDS = frozenset(
    [
        "SEED",
        "TIME_LIMIT",
        "TOTAL_TIME_LIMIT",
        "PROBLEM_FILE",
        "TOUR_FILE",
        "OUTPUT_TOUR_FILE",
        "PI_FILE",
        "INITIAL_TOUR_FILE",
        "INPUT_TOUR_FILE",
        "MERGE_TOUR_FILE",
        "CANDIDATE_FILE",
        "OPTIMUM",
        "STOP_AT_OPTIMUM",
    ]
)


# A value that reaches LKH's parameter text is a number or a few plain words: nothing in it
# can end its line or start another keyword (issue 21: a newline in an option once wrote
# "OUTPUT_TOUR_FILE = /anywhere" into the parameters).
_WORD = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]*")
_MAX_INT = 2**31 - 1  # LKH reads its integers as C ints
# what each keyword's value starts with: an integer (words may follow: "5 SPECIAL"), YES/NO
_LEADING_INTEGER = frozenset(
    [
        "ASCENT_CANDIDATES",
        "BACKBONE_TRIALS",
        "EXTRA_CANDIDATES",
        "INITIAL_PERIOD",
        "INITIAL_STEP_SIZE",
        "KICK_TYPE",
        "KICKS",
        "MAX_BREADTH",
        "MAX_CANDIDATES",
        "MAX_SWAPS",
        "MAX_TRIALS",
        "MOVE_TYPE",
        "NONSEQUENTIAL_MOVE_TYPE",
        "PATCHING_A",
        "PATCHING_C",
        "POPULATION_SIZE",
        "PRECISION",
        "RUNS",
        "SUBSEQUENT_MOVE_TYPE",
    ]
)
_YES_NO = frozenset(
    ["BACKTRACKING", "GAIN23", "GAIN_CRITERION", "RESTRICTED_SEARCH", "SUBGRADIENT", "SUBSEQUENT_PATCHING"]
)
# The numbers LKH survives: its own lower bounds (ReadParameters.c, where a value below one
# ends the process), and upper bounds far above any useful setting but below what it cannot
# allocate or finish (MAX_SWAPS = 2^31 - 1 crashed the worker, PRECISION = 2^31 - 1 left no
# room for costs, INITIAL_PERIOD and POPULATION_SIZE = 2^31 - 1 stalled the warm-up).  Measured
# at the bounds (10 trials on n100-m20-000, 2 cores): INITIAL_PERIOD 10^4 11 s, MOVE_TYPE 6
# 2.3 s, PATCHING_C 3 10 s, MAX_CANDIDATES 100 2.8 s; MOVE_TYPE, SUBSEQUENT_MOVE_TYPE and
# PATCHING_C 10 and INITIAL_PERIOD 10^5 (36 s) took more than 60 s or nearly.
PARAMETER_RANGES: dict[str, Range] = {
    "ASCENT_CANDIDATES": Range(2, 1000),
    "BACKBONE_TRIALS": Range(0, 1000),
    "EXCESS": Range(0.0, 1e6),
    "EXTRA_CANDIDATES": Range(0, 100),
    "INITIAL_PERIOD": Range(0, 10_000),
    "INITIAL_STEP_SIZE": Range(1, 1000),
    "KICK_TYPE": Range(4, 20, or_zero=True),
    "KICKS": Range(0, 1000),
    "MAX_BREADTH": Range(0, _MAX_INT),
    "MAX_CANDIDATES": Range(0, 100),
    "MAX_SWAPS": Range(1, 10_000),
    "MAX_TRIALS": Range(1, 100_000_000),
    "MOVE_TYPE": Range(2, 6),
    "NONSEQUENTIAL_MOVE_TYPE": Range(4, 20),
    "PATCHING_A": Range(0, 10),
    "PATCHING_C": Range(0, 3),
    "POPULATION_SIZE": Range(0, 100),
    "PRECISION": Range(1, 1000),
    "RUNS": Range(1, 10_000),
    "SUBSEQUENT_MOVE_TYPE": Range(2, 6, or_zero=True),
}


def plain_value(key: str, value: Any) -> str:
    """``value`` as LKH parameter text: a finite number, YES/NO for a bool, or at most three
    plain words (``5 SPECIAL``, ``ALPHA``); anything else is refused."""
    if isinstance(value, bool):
        return "YES" if value else "NO"
    if isinstance(value, int):
        if key in _YES_NO:
            raise ConfigError(f"lkh: {key} = {value} must be YES or NO")
        if not 0 <= value <= _MAX_INT:
            raise ConfigError(f"lkh: {key} = {value} is outside 0..{_MAX_INT}")
        return str(value)
    if isinstance(value, float):
        if key in _LEADING_INTEGER | _YES_NO:
            raise ConfigError(
                f"lkh: {key} = {value!r} must be an integer"
                if key in _LEADING_INTEGER
                else f"lkh: {key} = {value!r} must be YES or NO"
            )
        if not math.isfinite(value) or value < 0:
            raise ConfigError(f"lkh: {key} = {value!r} must be a finite number >= 0")
        return repr(value)
    words = value.split(" ") if isinstance(value, str) else []
    if not 1 <= len(words) <= 3 or not all(_WORD.fullmatch(w) for w in words):
        raise ConfigError(
            f"lkh: {key} = {_shown(value)} is not a plain LKH value (a number, "
            "YES/NO or up to three words of letters, digits, '_', '.', '+', '-')"
        )
    if key in _LEADING_INTEGER and not (words[0].isdigit() and int(words[0]) <= _MAX_INT):
        raise ConfigError(f"lkh: {key} = {_shown(value)} must start with an integer")
    if key in _YES_NO and value.upper() not in ("YES", "NO"):
        raise ConfigError(f"lkh: {key} = {_shown(value)} must be YES or NO")
    if key == "EXCESS":
        try:
            if not 0 <= float(value) < math.inf:
                raise ValueError
        except ValueError:
            raise ConfigError(f"lkh: EXCESS = {_shown(value)} must be a number >= 0") from None
    return value


def lkh_seed(seed: int) -> int:
    """LKH's SEED for a harness seed: positive (0 would mean the clock) and a C int."""
    return seed % (2**31 - 2) + 1


def user_parameters(params: Mapping[str, Any] | None) -> dict[str, Any]:
    """A user's raw LKH parameters with upper-case keys, refusing what the harness owns."""
    out: dict[str, Any] = {}
    for key, value in (params or {}).items():
        k = str(key).upper()
        if k in HARNESS_KEYWORDS:
            raise ConfigError(f"lkh: parameter {k} is set by the harness (seed, budget, files)")
        if k not in USER_KEYWORDS:
            raise ConfigError(f"lkh: unknown LKH parameter {_shown(k)}; known: {', '.join(sorted(USER_KEYWORDS))}")
        if k in PARAMETER_RANGES:  # first: its message names the range
            number = (
                value
                if isinstance(value, (int, float)) and not isinstance(value, bool)
                else _leading_number(str(key), k, plain_value(k, value))
            )
            PARAMETER_RANGES[k].check("lkh", str(key), number)
        text = plain_value(k, value)
        out[k] = text if isinstance(value, bool) else value
    return out


def _leading_number(key: str, keyword: str, text: str) -> float:
    """The number an LKH value starts with (``5 SPECIAL``, ``0.5``); YES or NO is none."""
    word = text.split(" ")[0]
    try:
        return float(word) if keyword == "EXCESS" else int(word)
    except ValueError:
        raise ConfigError(f"lkh: {key} must be {PARAMETER_RANGES[keyword]}, got {_shown(text)}") from None


def _shown(text: str, limit: int = 40) -> str:
    text = repr(text)
    return text if len(text) <= limit else text[:limit] + "..."


def preset_parameters(preset: str, overrides: Mapping[str, Any]) -> dict[str, Any]:
    """The preset's parameters updated with the user's (a user's MAX_TRIALS replaces the
    preset's trials per vertex)."""
    if preset not in PRESETS:
        raise ConfigError(f"lkh: unknown preset {preset!r}; choose {', '.join(PRESETS)}")
    params = {**PRESETS[preset], **overrides}
    if "MAX_TRIALS" in overrides:
        for key in _SIZING:
            params.pop(key)
    return params


def sized_parameters(params: Mapping[str, Any], n: int) -> dict[str, Any]:
    """LKH parameters for an instance of n vertices: MAX_TRIALS from the trials per vertex."""
    out = dict(params)
    if "trials_per_vertex" in out:
        per_vertex, floor = out.pop("trials_per_vertex"), out.pop("min_trials")
        out["MAX_TRIALS"] = max(floor, math.ceil(per_vertex * n))
    return out


# Under a time limit from this many vertices, MAX_CANDIDATES is TIMED_LARGE_CANDIDATES (unless
# the user set it): there the candidate set is alpha-nearness without the ascent, and 10 of
# them left LKH far from GLKH.  At 1 s per 20 clusters (one seed, 2-core machine, one worker
# beside another), mean gap of MAX_CANDIDATES = 5/10/15/20/30/40 on the five GTSPLIB files of
# 1,000-1,084 vertices to their best known: 3.40/1.71/0.96/0.73/0.71/1.20%; on instances 0-4,
# to the stored references, n1000-m200 16.4% (10) against 9.0% (20), n500-m100 7.5% against
# 6.1%, but n200-m40 0.02% against 0.47%, so below 500 vertices it stays 10.
TIMED_LARGE_N = 500
TIMED_LARGE_CANDIDATES = 20


def timed_parameters(params: Mapping[str, Any], user: Mapping[str, Any], n: int) -> dict[str, Any]:
    """The parameters for a time-limited run on ``n`` vertices: LKH's own ascent unless
    ``user`` set one, and more candidates from :data:`TIMED_LARGE_N` vertices."""
    out = {k: v for k, v in params.items() if k not in GLKH_ASCENT or k in user}
    if n >= TIMED_LARGE_N and "MAX_CANDIDATES" not in user:
        out["MAX_CANDIDATES"] = TIMED_LARGE_CANDIDATES
    return out


def apply_work_limit(params: dict[str, Any], work_limit: int | None) -> dict[str, Any]:
    """``work_limit`` trials in all: RUNS = min(RUNS, work_limit), MAX_TRIALS = the rest."""
    if work_limit is None:
        return params
    runs = max(1, min(int(params.get("RUNS", 1)), work_limit))
    return {**params, "RUNS": runs, "MAX_TRIALS": max(1, work_limit // runs)}
