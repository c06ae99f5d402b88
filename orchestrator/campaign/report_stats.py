"""Statistics of the campaign report: mean, spread and Student-t confidence intervals over runs.

A group of runs (a scenario, a level of a design factor) gives each metric the values of its
completed runs with a finite value. For ``n`` values ``x_1..x_n``:

* ``mean = sum(x) / n``; ``std`` = the sample standard deviation (``ddof = 1``, None for n = 1);
* the **95 % confidence interval of the mean** is ``mean -+ t_{0.975, n-1} std / sqrt(n)``, with
  ``t_{0.975, n-1}`` the 97.5 % quantile of Student's t distribution with ``n - 1`` degrees of
  freedom (``scipy.special.stdtrit``, as ``scipy.stats.t.ppf``); None for n < 2. It assumes independent runs (one per seed)
  and a mean that is about normally distributed (the central limit theorem for n of 30 or more).
* A **paired comparison** of B against A on the same seeds (and the same other design values)
  takes the differences ``d_i = B_i - A_i`` of the matched runs and gives their mean, std and
  95 % interval the same way; the difference is *significant at 5 %* when the interval
  excludes 0 (a paired t-test).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple

#: Level of the confidence intervals.
CONFIDENCE = 0.95


@lru_cache(maxsize=None)
def t_quantile(degrees_of_freedom: int, confidence: float = CONFIDENCE) -> float:
    """``t_{(1 + confidence) / 2, dof}``: the two-sided Student-t quantile (2.0096 for 49 dof;
    ``scipy.special.stdtrit``, what ``scipy.stats.t.ppf`` computes, without importing scipy.stats)."""
    from scipy.special import stdtrit

    return float(stdtrit(degrees_of_freedom, 0.5 + confidence / 2.0))


def finite(value: Any) -> bool:
    """A number that is not a bool, NaN or infinite."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


@dataclass(frozen=True)
class Stats:
    """Statistics of one group of values (None where undefined)."""

    n: int
    mean: Optional[float]
    std: Optional[float]
    low: Optional[float]  # 95 % confidence interval of the mean
    high: Optional[float]
    min: Optional[float]
    median: Optional[float]
    max: Optional[float]

    @property
    def significant(self) -> Optional[bool]:
        """The interval excludes 0 (None without an interval)."""
        if self.low is None or self.high is None:
            return None
        return self.low > 0.0 or self.high < 0.0


def describe(values: Iterable[Any]) -> Stats:
    """:class:`Stats` of the finite numbers in ``values`` (others are left out)."""
    import numpy as np

    data = np.asarray([float(v) for v in values if finite(v)], dtype=float)
    n = int(data.size)
    if n == 0:
        return Stats(0, None, None, None, None, None, None, None)
    mean = float(np.mean(data))
    if n == 1:
        return Stats(1, mean, None, None, None, mean, mean, mean)
    std = float(np.std(data, ddof=1))
    half = t_quantile(n - 1) * std / math.sqrt(n)
    return Stats(n, mean, std, mean - half, mean + half, float(np.min(data)), float(np.median(data)),
                 float(np.max(data)))


def paired(rows_a: Sequence[Dict[str, Any]], rows_b: Sequence[Dict[str, Any]], metric: str,
           key_columns: Sequence[str]) -> Tuple[Stats, int]:
    """Stats of ``B - A`` over the runs of A and B matched by ``key_columns`` (e.g. the seed and
    the design factors), and how many matched pairs had no finite value on one side."""
    def key(row: Dict[str, Any]) -> Tuple:
        return tuple(row.get(c) for c in key_columns)

    by_key = {key(r): r for r in rows_a}
    differences: List[float] = []
    missing = 0
    for row in rows_b:
        match = by_key.get(key(row))
        if match is None:
            continue
        a, b = match.get(metric), row.get(metric)
        if finite(a) and finite(b):
            differences.append(float(b) - float(a))
        else:
            missing += 1
    return describe(differences), missing


def within_run(rows: Sequence[Dict[str, Any]], first: str, second: str) -> Tuple[Stats, int]:
    """Stats of ``second - first`` over ``rows`` (two metrics of the same runs), and how many runs
    had no finite value of one of them."""
    differences = [float(r[second]) - float(r[first]) for r in rows if finite(r.get(first)) and finite(r.get(second))]
    return describe(differences), len(rows) - len(differences)
