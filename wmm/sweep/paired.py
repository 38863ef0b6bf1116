r"""The paired comparison of a sweep's methods, from the rows of its runs.csv.

The methods of a sweep run on the same scenes, so the comparison that does not depend
on which scenes were drawn is the paired one: scene by scene, method B against method A.
Every function takes the rows of runs.csv as :class:`csv.DictReader` gives them (the
columns of :mod:`wmm.sweep.report`, every value a string).

* :func:`success_table`: per method (and robot, scene kind, or any column) the runs,
  the successes, the rate and its 95 % Wilson score interval (Wilson 1927), from
  ``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")``
  (:func:`wilson_interval`); :func:`groups` gives the rows of each group.
* :func:`paired_tests`: on the scenes both methods ran,

  - success: the exact McNemar test. Under the null hypothesis that both methods
    succeed equally often, a pair where only one of them succeeded is A's or B's with
    probability 1/2, so the ``b`` pairs only A won out of the ``b + c`` discordant
    ones are Binomial(b + c, 1/2): ``scipy.stats.binomtest(b, b + c)``, two-sided.
  - each measure (:data:`MEASURES`): the Wilcoxon signed-rank test of the paired
    differences :math:`d_i = x_{B,i} - x_{A,i}` (``scipy.stats.wilcoxon``,
    two-sided, ``zero_method="wilcox"``: a pair with equal values says nothing about
    the direction and is dropped from the ranks; such pairs are counted as
    ``ties``), the median of the :math:`d_i`, and its exact distribution-free 95 %
    interval :math:`[d_{(k)}, d_{(n+1-k)}]`: the number of differences below the
    median is Binomial(n, 1/2), so with ``k = scipy.stats.binom.ppf(0.025, n, 0.5)``
    the interval covers the median with probability
    :math:`1 - 2 P(X \le k - 1) \ge 0.95` (the sign test's interval; none for
    ``n <= 5``). It is exact for any distribution of the differences and needs no
    random resampling, so the same rows give the same interval.

  A pair whose measure is missing for either run (a run refused before it started,
  one that raised, a quantity the run did not record) or not finite (the clearance of
  a scene without obstacles is infinite) is left out of that measure's test and
  counted in ``missing``; time to goal is over the pairs where both runs succeeded,
  the others counted in ``not_both_succeeded``.
* :func:`cdf_plots`: the empirical distribution function per method of each measure,
  one PNG per measure, the same bytes for the same rows.
* ``markdown_*``: the results as Markdown tables (``fmt_*``: numbers to 3 significant
  digits, p-values as ``2.3e-05``).

A *scene* is the run's ``source`` (its scenario file, or the generated scene's label
``generate(seed=S, robot=R):name``), ``seed`` and ``grid``: runs.csv's ``scenario``
column is the summary's, empty for a run refused before it started or one that raised,
whose scene still counts (as a failure) in the comparison of success.
"""

from __future__ import annotations

import io
import json
import math
import re
from collections import defaultdict
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy import stats

from ..errors import WmmError, format_choices

__all__ = [
    "DEFAULT_MEASURES",
    "MEASURES",
    "ComparisonError",
    "McNemarResult",
    "Measure",
    "MeasureComparison",
    "PairedComparison",
    "QuantileRow",
    "SuccessRow",
    "SuccessTable",
    "cdf_plots",
    "figure_png",
    "fmt_interval",
    "fmt_number",
    "fmt_p",
    "groups",
    "markdown_mcnemar",
    "markdown_measures",
    "markdown_quantiles",
    "markdown_success",
    "paired_by",
    "paired_tests",
    "quantile_table",
    "scene_kind",
    "scene_of",
    "success_table",
    "wilson_interval",
]

#: A row of runs.csv: column name -> text.
Row = Mapping[str, str]

#: The confidence level of every interval.
LEVEL = 0.95


class ComparisonError(WmmError):
    """A comparison was asked of rows that cannot give it: an unknown measure or column,
    a method compared with itself, a value that is not a number, or two runs of one
    method on the same scene."""


# ---------------------------------------------------------------------------- measures


def _number(row: Row, column: str) -> float | None:
    text = row.get(column, "")
    if text is None or text == "":
        return None
    try:
        return float(text)
    except ValueError:
        raise ComparisonError(
            f"run {row.get('key', '?')}: column {column!r} holds {text!r}, not a number"
        ) from None


def _torque_norm(row: Row) -> float | None:
    text = row.get("max_abs_torque", "")
    if not text:
        return None
    try:
        peaks = np.asarray(json.loads(text), dtype=float)
    except (ValueError, TypeError):
        raise ComparisonError(
            f"run {row.get('key', '?')}: column 'max_abs_torque' holds {text!r}, not a list of numbers"
        ) from None
    return float(np.linalg.norm(peaks))


@dataclass(frozen=True)
class Measure:
    """A continuous quantity of a run, read from its row of runs.csv.

    Attributes:
        name: the measure's name (tables, file names).
        label: what it is, with its unit (axis labels, tables).
        read: the value of a row, or None where the row has none.
        success_only: only runs that succeeded have it (time to goal); a pair needs both.
    """

    name: str
    label: str
    read: Callable[[Row], float | None]
    success_only: bool = False


def _column(name: str, label: str, column: str | None = None, success_only: bool = False):
    col = column or name
    return Measure(name, label, lambda row: _number(row, col), success_only)


#: The measures of a run that :func:`paired_tests` and :func:`cdf_plots` know, by name.
#: Control effort is the Euclidean norm of the per-joint peak torques
#: ``max_abs_torque`` [N m] (wheels and arm joints, the start transient included): the
#: summary records each joint's peak, not the torque's history, so an integral of
#: the squared torque over the run cannot be formed from runs.csv.
MEASURES: dict[str, Measure] = {
    m.name: m
    for m in (
        _column(
            "min_manipulability_after_transient",
            "smallest arm manipulability after the start transient [m^3]",
        ),
        _column("min_clearance_m", "smallest clearance to the obstacles [m]"),
        _column("time_to_goal_s", "time to goal [s]", "sim_time_s", success_only=True),
        _column("platform_path_m", "platform path length [m]", "measure_platform_path_m"),
        _column("ee_path_m", "end-effector path length [m]", "measure_ee_path_m"),
        Measure("torque_peak_norm_Nm", "norm of the joints' peak torques [N m]", _torque_norm),
        _column("wall_time_s", "wall time of the run [s]", "measure_wall_time_s"),
        _column("ga_calls", "GA calls during the run [-]"),
    )
}

#: What :func:`paired_tests` and :func:`cdf_plots` compare unless told otherwise.
DEFAULT_MEASURES: tuple[str, ...] = (
    "min_manipulability_after_transient",
    "min_clearance_m",
    "time_to_goal_s",
    "platform_path_m",
    "ee_path_m",
    "torque_peak_norm_Nm",
)


def _measures(measures: Iterable[str | Measure]) -> list[Measure]:
    out = []
    for m in measures:
        if isinstance(m, Measure):
            out.append(m)
        elif m in MEASURES:
            out.append(MEASURES[m])
        else:
            raise ComparisonError(
                f"unknown measure {m!r}; measures are: {format_choices(MEASURES)}"
            )
    return out


def _value(measure: Measure, row: Row) -> float | None:
    """The measure's value of a run, None where missing, not finite, or (time to goal)
    where the run did not succeed."""
    if measure.success_only and not _success(row):
        return None
    v = measure.read(row)
    return v if v is not None and math.isfinite(v) else None


# ------------------------------------------------------------------------------ scenes


def _success(row: Row) -> bool:
    """The run succeeded (a refused or failed run has an empty or ``False`` cell)."""
    return row.get("success") == "True"


def scene_of(row: Row) -> tuple[str, str, str]:
    """The scene a run ran on: its ``(source, seed, grid)`` (module docstring)."""
    return row["source"], row.get("seed", ""), row.get("grid", "")


#: A generated scene's label: ``generate(seed=S, robot=R):scene_R_S_INDEX``.
_GENERATED = re.compile(r"^generate\(.*\):scene_.+_\d+_(?P<index>\d+)$")


def scene_kind(row: Row) -> str:
    """The layout of a generated scene (``field``, ``wall``, ``trap``, ``corridor``:
    :mod:`wmm.scenes.layouts`); ``file`` for a scenario file.

    A row's own ``kind`` column is taken where runs.csv has one. Otherwise the kind is
    that of the generator: scene ``i`` gets ``KINDS[i % len(KINDS)]`` (a sweep's
    ``generate`` block draws every layout in turn), ``i`` the last number of its name.
    """
    if row.get("kind"):
        return row["kind"]
    match = _GENERATED.match(row.get("source", ""))
    if match is None:
        return "file"
    from ..scenes.layouts import KINDS

    return KINDS[int(match["index"]) % len(KINDS)]


def _robots(rows: Sequence[Row]) -> dict[tuple[str, str, str], str]:
    """Each scene's robot, from any of its runs that recorded one (a refused run's row
    has no summary, so no ``robot``)."""
    out: dict[tuple[str, str, str], str] = {}
    for r in rows:
        if r.get("robot"):
            out.setdefault(scene_of(r), r["robot"])
    return out


def _grouper(rows: Sequence[Row], by: Sequence[str]) -> Callable[[Row], tuple[str, ...]]:
    columns = set(rows[0]) if rows else set()
    bad = [b for b in by if b not in columns and b not in ("kind", "robot", "method")]
    if bad:
        raise ComparisonError(
            f"cannot group by {bad}: not a column of runs.csv nor 'kind'; columns are: "
            f"{format_choices(sorted(columns))}"
        )
    robots = _robots(rows)

    def value(row: Row, name: str) -> str:
        if name == "kind":
            return scene_kind(row)
        if name == "robot":
            return row.get("robot") or robots.get(scene_of(row), "?")
        return row.get(name, "")

    return lambda row: tuple(value(row, b) for b in by)


def _sort_key(by: Sequence[str], methods: Sequence[str] | None):
    order = {m: i for i, m in enumerate(methods or ())}

    def key(group: tuple[str, ...]):
        return tuple(
            (order.get(v, len(order)), v) if name == "method" else (0, v)
            for name, v in zip(by, group, strict=True)
        )

    return key


# ----------------------------------------------------------------------------- success


class SuccessRow(NamedTuple):
    """The success of one group of runs.

    Attributes:
        group: the values of the table's ``by`` columns, in order.
        runs: runs in the group (refused and failed ones included).
        successes: runs that succeeded.
        rate: ``successes / runs`` [-].
        low, high: its 95 % Wilson score interval [-].
    """

    group: tuple[str, ...]
    runs: int
    successes: int
    rate: float
    low: float
    high: float


class SuccessTable(NamedTuple):
    """:func:`success_table`'s result: the grouping columns and one row per group."""

    by: tuple[str, ...]
    rows: tuple[SuccessRow, ...]


def wilson_interval(successes: int, n: int) -> tuple[float, float]:
    """The 95 % Wilson score interval of the rate ``successes / n`` [-] (Wilson 1927:
    better than the normal approximation near 0 and 1 and for small samples), from
    ``scipy.stats.binomtest``; ``(nan, nan)`` for no run."""
    if n <= 0:
        return math.nan, math.nan
    ci = stats.binomtest(successes, n).proportion_ci(confidence_level=LEVEL, method="wilson")
    return float(ci.low), float(ci.high)


def groups(
    rows: Sequence[Row], by: Sequence[str] = ("method",), methods: Sequence[str] | None = None
) -> dict[tuple[str, ...], list[Row]]:
    """The rows by group (``by`` and ``methods`` as in :func:`success_table`), the groups
    in the tables' order: methods in the order given, other values sorted.

    Raises:
        ComparisonError: ``by`` names no column.
    """
    by = tuple(by)
    if methods is not None:
        keep = set(methods)
        rows = [r for r in rows if r["method"] in keep]
    group_of = _grouper(rows, by)
    out: dict[tuple[str, ...], list[Row]] = defaultdict(list)
    for r in rows:
        out[group_of(r)].append(r)
    return {g: out[g] for g in sorted(out, key=_sort_key(by, methods))}


def success_table(
    rows: Sequence[Row], by: Sequence[str] = ("method",), methods: Sequence[str] | None = None
) -> SuccessTable:
    """Runs, successes, rate and 95 % Wilson interval per group of runs.

    Args:
        rows: runs.csv's rows.
        by: the grouping: ``method``, ``robot`` (a refused run's robot is that of the
            other runs of its scene), ``kind`` (:func:`scene_kind`) or any column.
        methods: only these methods, in this order (default: every method, sorted).

    Raises:
        ComparisonError: ``by`` names no column.
    """
    out = []
    for g, rs in groups(rows, by, methods).items():
        n, k = len(rs), sum(1 for r in rs if _success(r))
        out.append(SuccessRow(g, n, k, k / n, *wilson_interval(k, n)))
    return SuccessTable(tuple(by), tuple(out))


# ------------------------------------------------------------------------------ paired


class McNemarResult(NamedTuple):
    """Success of A and B on the scenes both ran, and the exact McNemar test.

    Attributes:
        pairs: scenes both methods ran.
        a_only, b_only: scenes only A (only B) succeeded on: the discordant pairs.
        both, neither: scenes both (neither) succeeded on.
        pvalue: two-sided exact p of ``a_only`` against ``b_only`` (1 where no pair is
            discordant, nan where there is no pair).
    """

    pairs: int
    a_only: int
    b_only: int
    both: int
    neither: int
    pvalue: float


class MeasureComparison(NamedTuple):
    """One measure of B against A on the scenes both ran (module docstring).

    Attributes:
        measure, label: the measure's name and label (with its unit).
        pairs: pairs in the test.
        missing: pairs left out: the value missing or not finite for A, B or both.
        not_both_succeeded: pairs left out as one run did not succeed (time to goal).
        ties: pairs in the test with equal values (no rank in the Wilcoxon statistic).
        median_a, median_b: the medians of A's and B's values over the pairs
            [the measure's unit].
        median_diff: the median of the differences B - A [the measure's unit].
        low, high: its exact 95 % interval (nan for 5 pairs or fewer).
        statistic: the Wilcoxon statistic (the smaller of the signed-rank sums).
        pvalue: its two-sided p (1 where every pair is tied, nan for no pair).
    """

    measure: str
    label: str
    pairs: int
    missing: int
    not_both_succeeded: int
    ties: int
    median_a: float
    median_b: float
    median_diff: float
    low: float
    high: float
    statistic: float
    pvalue: float


class PairedComparison(NamedTuple):
    """Method B against method A on the scenes both ran.

    Attributes:
        a, b: the methods.
        group: the group's values (:func:`paired_by`), ``()`` for all the rows.
        only_a, only_b: scenes only A (only B) ran: left out.
        success: the McNemar comparison of success.
        measures: one comparison per measure, in the order asked.
    """

    a: str
    b: str
    group: tuple[str, ...]
    only_a: int
    only_b: int
    success: McNemarResult
    measures: tuple[MeasureComparison, ...]


def _mcnemar(pairs: list[tuple[Row, Row]]) -> McNemarResult:
    a_only = sum(1 for x, y in pairs if _success(x) and not _success(y))
    b_only = sum(1 for x, y in pairs if _success(y) and not _success(x))
    both = sum(1 for x, y in pairs if _success(x) and _success(y))
    n = a_only + b_only
    if not pairs:
        p = math.nan
    elif n == 0:
        p = 1.0  # the only possible outcome
    else:
        p = float(stats.binomtest(a_only, n, 0.5, alternative="two-sided").pvalue)
    return McNemarResult(len(pairs), a_only, b_only, both, len(pairs) - n - both, p)


def _median_interval(d: np.ndarray) -> tuple[float, float]:
    """The exact distribution-free 95 % interval of the median of ``d`` (module docstring)."""
    n = len(d)
    k = int(stats.binom.ppf((1.0 - LEVEL) / 2.0, n, 0.5)) if n else 0
    if k < 1:
        return math.nan, math.nan
    s = np.sort(d)
    return float(s[k - 1]), float(s[n - k])


def _median(v: np.ndarray) -> float:
    return float(np.median(v)) if len(v) else math.nan


def _compare(measure: Measure, pairs: list[tuple[Row, Row]]) -> MeasureComparison:
    xa, xb = [], []
    missing = lost = 0
    for x, y in pairs:
        if measure.success_only and not (_success(x) and _success(y)):
            lost += 1
            continue
        va, vb = _value(measure, x), _value(measure, y)
        if va is None or vb is None:
            missing += 1
            continue
        xa.append(va)
        xb.append(vb)
    a, b = np.asarray(xa, float), np.asarray(xb, float)
    d = b - a
    n = len(d)
    ties = int(np.count_nonzero(d == 0.0))
    if n == 0:
        stat, p = math.nan, math.nan
    elif ties == n:
        stat, p = 0.0, 1.0  # no pair differs: no evidence either way
    else:
        res = stats.wilcoxon(d, zero_method="wilcox", alternative="two-sided")
        stat, p = float(res.statistic), float(res.pvalue)
    return MeasureComparison(
        measure.name,
        measure.label,
        n,
        missing,
        lost,
        ties,
        _median(a),
        _median(b),
        _median(d),
        *_median_interval(d),
        stat,
        p,
    )


def _by_scene(rows: Iterable[Row], method: str) -> dict[tuple[str, str, str], Row]:
    out: dict[tuple[str, str, str], Row] = {}
    for r in rows:
        if r["method"] != method:
            continue
        scene = scene_of(r)
        if scene in out:
            raise ComparisonError(
                f"runs {out[scene].get('key', '?')} and {r.get('key', '?')} are both method "
                f"{method!r} on the scene {scene}: a paired comparison needs one run per "
                "method and scene (rows of two sweeps concatenated?)"
            )
        out[scene] = r
    return out


def paired_tests(
    rows: Sequence[Row],
    a: str,
    b: str,
    measures: Sequence[str | Measure] = DEFAULT_MEASURES,
    group: tuple[str, ...] = (),
) -> PairedComparison:
    """Method ``b`` against method ``a`` on the scenes both ran (module docstring): the
    exact McNemar test of success and, per measure, the Wilcoxon signed-rank test of the
    differences ``b - a``, their median and its 95 % interval.

    Args:
        rows: runs.csv's rows (any order; rows of other methods are ignored).
        a, b: the methods' names; a method without rows gives no pair.
        measures: names of :data:`MEASURES`, or :class:`Measure` s.
        group: a label kept in the result (:func:`paired_by`).

    Raises:
        ComparisonError: ``a == b``, an unknown measure, a value that is not a number,
            two runs of one method on one scene.
    """
    if a == b:
        raise ComparisonError(f"method {a!r} compared with itself")
    ms = _measures(measures)
    ra, rb = _by_scene(rows, a), _by_scene(rows, b)
    scenes = sorted(ra.keys() & rb.keys())
    pairs = [(ra[s], rb[s]) for s in scenes]
    return PairedComparison(
        a,
        b,
        tuple(group),
        len(ra.keys() - rb.keys()),
        len(rb.keys() - ra.keys()),
        _mcnemar(pairs),
        tuple(_compare(m, pairs) for m in ms),
    )


def paired_by(
    rows: Sequence[Row],
    a: str,
    b: str,
    by: Sequence[str] = ("robot",),
    measures: Sequence[str | Measure] = DEFAULT_MEASURES,
) -> tuple[PairedComparison, ...]:
    """:func:`paired_tests` on each group of rows (``by`` as in :func:`success_table`;
    the groups sorted), each result labelled with its group's values."""
    by = tuple(by)
    if "method" in by:
        raise ComparisonError("a paired comparison cannot be grouped by method")
    group_of = _grouper(rows, by)
    groups: dict[tuple[str, ...], list[Row]] = defaultdict(list)
    for r in rows:
        groups[group_of(r)].append(r)
    return tuple(paired_tests(groups[g], a, b, measures, g) for g in sorted(groups))


# ----------------------------------------------------------------------------- quantiles


class QuantileRow(NamedTuple):
    """A measure's distribution over one method's runs.

    Attributes:
        method, measure: the method and the measure's name.
        runs: runs with a finite value (of the runs that succeeded, for time to goal).
        quantiles: ``(q, value)`` for each quantile asked [the measure's unit].
    """

    method: str
    measure: str
    runs: int
    quantiles: tuple[tuple[float, float], ...]


def _values(rows: Iterable[Row], measure: Measure, method: str) -> np.ndarray:
    vals = [_value(measure, r) for r in rows if r["method"] == method]
    return np.asarray([v for v in vals if v is not None], float)


def quantile_table(
    rows: Sequence[Row],
    measures: Sequence[str | Measure] = DEFAULT_MEASURES,
    methods: Sequence[str] | None = None,
    q: Sequence[float] = (0.1, 0.5, 0.9),
) -> tuple[QuantileRow, ...]:
    """Per measure and method, the quantiles ``q`` of its runs' values (``numpy.quantile``,
    linear interpolation; nan for no run), unpaired: each method over all its runs."""
    ms = _measures(measures)
    names = list(methods) if methods is not None else sorted({r["method"] for r in rows})
    out = []
    for m in ms:
        for method in names:
            v = _values(rows, m, method)
            qs = tuple((float(p), float(np.quantile(v, p)) if len(v) else math.nan) for p in q)
            out.append(QuantileRow(method, m.name, len(v), qs))
    return tuple(out)


# -------------------------------------------------------------------------------- plots


def cdf_plots(
    rows: Sequence[Row],
    measures: Sequence[str | Measure] = DEFAULT_MEASURES,
    methods: Sequence[str] | None = None,
    prefix: str = "cdf_",
) -> dict[str, bytes]:
    """``{prefix + measure name + ".png": PNG}``: per measure, the empirical distribution
    function of each method's values (its runs with a finite value; time to goal: the
    runs that succeeded). The PNGs embed no date or version, so the same rows give the
    same bytes."""
    # A Figure of its own, not pyplot: no global backend or figure state to change.
    from matplotlib.figure import Figure

    ms = _measures(measures)
    names = list(methods) if methods is not None else sorted({r["method"] for r in rows})
    out = {}
    for m in ms:
        fig = Figure(figsize=(7, 4))
        ax = fig.subplots()
        for method in names:
            v = np.sort(_values(rows, m, method))
            if not len(v):
                continue
            y = np.arange(1, len(v) + 1) / len(v)
            ax.step(np.r_[v[0], v], np.r_[0.0, y], where="post", label=f"{method} ({len(v)} runs)")
        ax.set_xlabel(m.label)
        ax.set_ylabel("fraction of runs at or below")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(True, alpha=0.3)
        if ax.lines:
            ax.legend(loc="best")
        out[f"{prefix}{m.name}.png"] = figure_png(fig)
    return out


def figure_png(fig) -> bytes:
    """A figure as PNG bytes, laid out, at 110 dpi, with no software tag: the same rows give
    the same bytes (the report's and the results page's plots)."""
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    return buf.getvalue()


# ----------------------------------------------------------------------------- markdown


def fmt_number(x: float) -> str:
    """A number for a table: 3 significant digits; n/a for nan; thousands without an exponent."""
    if not math.isfinite(x):
        return "n/a"
    if x == 0:
        return "0"
    r = float(f"{x:.3g}")
    if abs(r) >= 1000:
        return f"{r:,.0f}"
    return f"{r:#.3g}".rstrip(".")  # '#': keep the trailing zeros (96.0, 0.170)


def fmt_p(p: float) -> str:
    """A p-value for a table: ``2.3e-05``; n/a for nan."""
    return "n/a" if not math.isfinite(p) else f"{p:.1e}"


def _cell(text: str) -> str:
    """Text for a Markdown table's cell (a ``|`` would end the cell)."""
    return str(text).replace("|", "\\|")


def fmt_interval(lo: float, hi: float, unit: str = "") -> str:
    """An interval for a table: ``0.0123 to 0.0456`` (``unit`` appended); n/a if unbounded."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "n/a"
    return f"{fmt_number(lo)} to {fmt_number(hi)}{unit}"


def markdown_success(table: SuccessTable) -> list[str]:
    """The lines of a Markdown table of :func:`success_table`'s result (rates in %)."""
    lines = [
        "| " + " | ".join(table.by) + " | runs | successes | rate | 95 % interval |",
        "|" + " --- |" * (len(table.by) + 4),
    ]
    for r in table.rows:
        lines.append(
            "| "
            + " | ".join(
                f"`{_cell(v)}`" if b == "method" else _cell(v)
                for b, v in zip(table.by, r.group, strict=True)
            )
            + f" | {r.runs} | {r.successes} | {fmt_number(100 * r.rate)} % | "
            + fmt_interval(100 * r.low, 100 * r.high, " %")
            + " |"
        )
    return lines


def _group_cells(results: Sequence[PairedComparison]) -> tuple[int, Callable]:
    width = max((len(r.group) for r in results), default=0)
    return (
        width,
        lambda r: "".join(f"{_cell(v)} | " for v in r.group) + "| " * (width - len(r.group)),
    )


def markdown_mcnemar(results: Sequence[PairedComparison], group: Sequence[str] = ()) -> list[str]:
    """The lines of a Markdown table of success, one row per comparison: the scenes both
    ran, the discordant and concordant counts, the exact McNemar p. ``group`` names the
    columns of the results' groups (:func:`paired_by`)."""
    width, cells = _group_cells(results)
    names = [*group, *[""] * (width - len(group))][:width]
    lines = [
        "| "
        + "".join(f"{n} | " for n in names)
        + "A | B | scenes both ran | only A succeeded | only B succeeded | both | neither | McNemar p |",
        "|" + " --- |" * (width + 8),
    ]
    for r in results:
        s = r.success
        lines.append(
            f"| {cells(r)}`{_cell(r.a)}` | `{_cell(r.b)}` | {s.pairs} | {s.a_only} | {s.b_only} | {s.both} | "
            f"{s.neither} | {fmt_p(s.pvalue)} |"
        )
    return lines


def markdown_measures(results: Sequence[PairedComparison], group: Sequence[str] = ()) -> list[str]:
    """The lines of a Markdown table of the measures, one row per comparison and measure:
    pairs (and left out), the medians of A and B, the median of B - A with its 95 %
    interval, the Wilcoxon p."""
    width, cells = _group_cells(results)
    names = [*group, *[""] * (width - len(group))][:width]
    lines = [
        "| "
        + "".join(f"{n} | " for n in names)
        + "A | B | measure | pairs | left out (missing, not both succeeded) | ties | median A | "
        "median B | median B - A | 95 % interval | Wilcoxon p |",
        "|" + " --- |" * (width + 11),
    ]
    for r in results:
        for m in r.measures:
            lines.append(
                f"| {cells(r)}`{_cell(r.a)}` | `{_cell(r.b)}` | {_cell(m.label)} | {m.pairs} | "
                f"{m.missing}, {m.not_both_succeeded} | {m.ties} | {fmt_number(m.median_a)} | "
                f"{fmt_number(m.median_b)} | {fmt_number(m.median_diff)} | {fmt_interval(m.low, m.high)} | "
                f"{fmt_p(m.pvalue)} |"
            )
    return lines


def markdown_quantiles(table: Sequence[QuantileRow]) -> list[str]:
    """The lines of a Markdown table of :func:`quantile_table`'s result."""
    qs = [q for q, _ in table[0].quantiles] if table else []
    lines = [
        "| measure | method | runs | " + " | ".join(f"{100 * q:g} %" for q in qs) + " |",
        "|" + " --- |" * (3 + len(qs)),
    ]
    for r in table:
        label = MEASURES[r.measure].label if r.measure in MEASURES else r.measure
        lines.append(
            f"| {_cell(label)} | `{_cell(r.method)}` | {r.runs} | "
            + " | ".join(fmt_number(v) for _, v in r.quantiles)
            + " |"
        )
    return lines
