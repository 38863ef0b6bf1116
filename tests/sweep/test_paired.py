"""The paired comparison of a sweep's methods (wmm.sweep.paired): known answers computed
here independently of scipy's tests, pairing by scene, missing measures left out, the
plots' bytes, and the 1,000 rows of docs/data/benchmark-methods-250.csv."""

from __future__ import annotations

import csv
import io
import itertools
import math
import random

import numpy as np
import pytest
from helpers import REPO, assert_close
from scipy.stats import binom

from wmm.errors import WmmError
from wmm.sweep import paired
from wmm.sweep.report import runs_table

BENCHMARK = REPO / "docs" / "data" / "benchmark-methods-250.csv"


def record(scene: int, method: str, success: bool | None, **summary) -> dict:
    """A run record as wmm.sweep.execute writes it: ``success=None`` is a run refused
    before it started (no summary); ``summary`` sets the summary's keys."""
    key = f"{scene:03d}{method}"
    source = f"generate(seed=7, robot=paper):scene_paper_7_{scene:03d}"
    rec = {
        "key": key,
        "scenario": f"scene_paper_7_{scene:03d}",
        "source": source,
        "method": method,
        "seed": None,
        "grid": {},
        "measures": {},
        "failures": [],
    }
    if success is None:
        return rec | {"status": "refused", "reason": "no collision-free way", "summary": None}
    s = {
        "scenario": rec["scenario"],
        "robot": "wmm",
        "success": success,
        "status": "stopped",
        "reason": "goal reached at t = 1 s" if success else "planner stalled (no progress)",
        "sim_time_s": 50.0,
        "min_manipulability_after_transient": 0.1,
        "min_clearance_m": 1.0,
        "max_abs_torque": [3.0, 4.0],
    } | summary
    measures = {k: s.pop(k) for k in list(s) if k in ("platform_path_m", "ee_path_m")}
    return rec | {
        "status": "done",
        "reason": s["reason"],
        "summary": s,
        "success": success,
        "measures": measures,
    }


def csv_rows(records: list[dict]) -> list[dict[str, str]]:
    """The records through runs.csv's writer and csv.DictReader, as a sweep's report
    writes and a reader reads them."""
    for r in records:
        r.setdefault("success", False)
    table = runs_table({r["key"]: r for r in records})
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(table[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(table)
    return list(csv.DictReader(io.StringIO(buf.getvalue())))


def measure(result: paired.PairedComparison, name: str) -> paired.MeasureComparison:
    (m,) = [m for m in result.measures if m.measure == name]
    return m


def test_mcnemar_exact_p_of_known_counts():
    # 10 scenes only A succeeded on, 2 only B, 5 both, 3 neither.
    wins = [(True, False)] * 10 + [(False, True)] * 2 + [(True, True)] * 5 + [(False, False)] * 3
    recs = []
    for i, (sa, sb) in enumerate(wins):
        recs += [record(i, "a", sa), record(i, "b", sb)]
    s = paired.paired_tests(csv_rows(recs), "a", "b").success
    assert (s.pairs, s.a_only, s.b_only, s.both, s.neither) == (20, 10, 2, 5, 3)
    # Under the null the discordant pairs are Binomial(12, 1/2): p = 2 P(X <= 2).
    expected = 2 * sum(math.comb(12, k) for k in range(3)) / 2**12
    assert_close(s.pvalue, expected, atol=1e-12, what="McNemar p")
    assert_close(expected, 0.0386, atol=5e-5)


def test_mcnemar_without_discordant_pairs_is_one():
    recs = [record(i, m, True) for i in range(4) for m in ("a", "b")]
    s = paired.paired_tests(csv_rows(recs), "a", "b").success
    assert (s.pairs, s.a_only, s.b_only, s.pvalue) == (4, 0, 0, 1.0)


def test_wilson_interval_of_42_in_250_against_the_closed_formula():
    recs = [record(i, "a", i < 42) for i in range(250)]
    (row,) = paired.success_table(csv_rows(recs)).rows
    assert (row.group, row.runs, row.successes) == (("a",), 250, 42)
    n, p, z = 250, 42 / 250, 1.959963984540054
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    assert_close([row.rate, row.low, row.high], [p, centre - half, centre + half], atol=1e-12)


def test_wilcoxon_and_the_median_on_a_case_counted_by_hand():
    # Differences b - a = -1, 2, 3, 4, 5: the ranks of |d| are 1..5, W- = 1.
    diffs = [-1.0, 2.0, 3.0, 4.0, 5.0]
    recs = []
    for i, d in enumerate(diffs):
        recs += [
            record(i, "a", True, min_clearance_m=1.0),
            record(i, "b", True, min_clearance_m=1.0 + d),
        ]
    m = measure(paired.paired_tests(csv_rows(recs), "a", "b"), "min_clearance_m")
    # Exact null distribution: each of the 2^5 sign patterns is equally likely; the
    # two-sided p is twice the share of patterns whose negative rank sum is <= 1.
    tail = sum(
        1
        for signs in itertools.product((0, 1), repeat=5)
        if sum(r * s for r, s in zip(range(1, 6), signs, strict=True)) <= 1
    )
    assert tail == 2
    assert (m.pairs, m.missing, m.ties) == (5, 0, 0)
    assert_close([m.statistic, m.pvalue], [1.0, 2 * tail / 32], atol=1e-12)
    assert_close([m.median_a, m.median_b, m.median_diff], [1.0, 4.0, 3.0], atol=1e-12)
    # Five pairs are too few for a 95 % interval of the median: 2 / 2^5 > 0.05.
    assert math.isnan(m.low) and math.isnan(m.high)


def test_median_interval_is_the_order_statistic_interval_of_the_tables():
    # n = 20: the distribution-free 95 % interval of the median is [d_(6), d_(15)]
    # (the sign test's table), covering with 1 - 2 P(Binomial(20, 1/2) <= 5) = 0.959.
    rng = np.random.default_rng(3)
    diffs = rng.normal(0.5, 1.0, 20)
    recs = []
    for i, d in enumerate(diffs):
        recs += [
            record(i, "a", True, min_manipulability_after_transient=0.2),
            record(i, "b", True, min_manipulability_after_transient=0.2 + float(d)),
        ]
    m = measure(paired.paired_tests(csv_rows(recs), "a", "b"), "min_manipulability_after_transient")
    s = np.sort(0.2 + diffs) - 0.2
    assert_close([m.low, m.high], [s[5], s[14]], atol=1e-12)
    assert_close(1 - 2 * binom.cdf(5, 20, 0.5), 0.9586, atol=1e-4)
    assert_close(m.median_diff, np.median(s), atol=1e-12)


def test_pairs_by_scene_whatever_the_order_and_leaves_out_unpaired_scenes():
    rng = np.random.default_rng(11)
    recs = []
    for i in range(30):
        recs.append(record(i, "a", bool(i % 3), sim_time_s=float(rng.uniform(40, 60))))
        recs.append(record(i, "b", bool(i % 4), sim_time_s=float(rng.uniform(40, 60))))
    recs.append(record(30, "a", True))  # a scene only A ran
    recs.append(record(31, "c", True))  # a method not compared
    rows = csv_rows(recs)
    first = paired.paired_tests(rows, "a", "b")
    shuffled = rows[:]
    random.Random(5).shuffle(shuffled)
    again = paired.paired_tests(shuffled, "a", "b")
    assert first == again
    assert (first.only_a, first.only_b, first.success.pairs) == (1, 0, 30)
    # swapped: the counts and the differences change sides, the p-values do not
    swapped = paired.paired_tests(rows, "b", "a")
    assert (swapped.success.a_only, swapped.success.b_only) == (
        first.success.b_only,
        first.success.a_only,
    )
    t, ts = measure(first, "time_to_goal_s"), measure(swapped, "time_to_goal_s")
    assert_close([ts.median_diff, ts.pvalue], [-t.median_diff, t.pvalue], atol=1e-12)


def test_missing_and_non_finite_measures_are_left_out_and_counted():
    recs = []
    for i in range(12):
        recs += [
            record(i, "a", True, min_clearance_m=1.0 + 0.1 * i, platform_path_m=20.0),
            record(i, "b", i != 0, min_clearance_m=1.2 + 0.1 * i, platform_path_m=21.0 + i),
        ]
    recs += [record(12, "a", True), record(12, "b", None)]  # B refused before it started
    recs += [
        record(13, "a", True, min_clearance_m=math.inf),
        record(13, "b", True, min_clearance_m=math.inf),
    ]
    rows = csv_rows(recs)
    r = paired.paired_tests(rows, "a", "b")
    assert r.success.pairs == 14
    assert (r.success.a_only, r.success.b_only, r.success.both) == (2, 0, 12)
    clearance = measure(r, "min_clearance_m")
    assert (clearance.pairs, clearance.missing) == (12, 2)  # the refused run, the infinite pair
    assert_close(clearance.median_diff, 0.2, atol=1e-12)
    time = measure(r, "time_to_goal_s")
    # scene 0 (B failed) and scene 12 (B refused) are not pairs of two successes
    assert (time.pairs, time.missing, time.not_both_succeeded) == (12, 0, 2)
    assert time.ties == 12 and time.pvalue == 1.0 and time.median_diff == 0.0
    path = measure(r, "platform_path_m")
    assert (path.pairs, path.missing) == (12, 2)  # scenes 12 and 13 have no path measure
    torque = measure(r, "torque_peak_norm_Nm")
    assert torque.pairs == 13 and torque.median_a == 5.0  # |(3, 4)|
    # The refused run counts as a failure of its robot's (taken from A's run of the scene).
    table = paired.success_table(rows, by=("robot", "method"))
    assert [(row.group, row.runs, row.successes) for row in table.rows] == [
        (("wmm", "a"), 14, 14),
        (("wmm", "b"), 14, 12),
    ]


def test_scene_kind_of_generated_scenes_and_files():
    from wmm.scenes.layouts import KINDS

    rows = csv_rows([record(i, "a", True) for i in range(8)])
    assert [paired.scene_kind(r) for r in rows] == [KINDS[i % len(KINDS)] for i in range(8)]
    assert paired.scene_kind({"source": "/home/u/scenarios/shelf.yaml"}) == "file"
    assert paired.scene_kind({"source": "x.yaml", "kind": "shelf"}) == "shelf"
    table = paired.success_table(rows, by=("kind",))
    assert [(r.group, r.runs) for r in table.rows] == [((k,), 2) for k in sorted(KINDS)]


def test_bad_requests_are_clear_errors():
    rows = csv_rows([record(i, m, True) for i in range(3) for m in ("a", "b")])
    with pytest.raises(paired.ComparisonError, match="compared with itself"):
        paired.paired_tests(rows, "a", "a")
    with pytest.raises(
        paired.ComparisonError, match="unknown measure 'speed'; measures are: .*'min_clearance_m'"
    ):
        paired.paired_tests(rows, "a", "b", measures=["speed"])
    with pytest.raises(paired.ComparisonError, match="cannot group by \\['colour'\\]"):
        paired.success_table(rows, by=("colour",))
    bad = [dict(r) for r in rows]
    bad[0]["min_clearance_m"] = "wide"
    with pytest.raises(paired.ComparisonError, match="column 'min_clearance_m' holds 'wide'"):
        paired.paired_tests(bad, "a", "b")
    with pytest.raises(paired.ComparisonError, match="one run per method and scene"):
        paired.paired_tests(rows + rows[:1], "a", "b")
    assert issubclass(paired.ComparisonError, WmmError)


def test_cdf_plots_are_the_same_bytes_each_time():
    rng = np.random.default_rng(2)
    recs = [
        record(
            i,
            m,
            bool(rng.random() < 0.8),
            min_manipulability_after_transient=float(rng.uniform(0.05, 0.2)),
        )
        for i in range(20)
        for m in ("a", "b")
    ]
    rows = csv_rows(recs)
    first = paired.cdf_plots(
        rows, ["min_manipulability_after_transient", "time_to_goal_s"], ["a", "b"]
    )
    again = paired.cdf_plots(
        list(reversed(rows)), ["min_manipulability_after_transient", "time_to_goal_s"], ["a", "b"]
    )
    assert sorted(first) == ["cdf_min_manipulability_after_transient.png", "cdf_time_to_goal_s.png"]
    assert first == again
    # a measure no run has still gives its (empty) figure
    assert set(paired.cdf_plots(rows, ["ee_path_m"], ["a"])) == {"cdf_ee_path_m.png"}
    for png in first.values():
        assert png.startswith(b"\x89PNG\r\n\x1a\n")
        assert b"Software" not in png and b"matplotlib" not in png.lower()


def test_markdown_numbers_to_three_digits_and_p_values():
    assert [
        paired.fmt_number(x) for x in (0.0012345, 96.0, 0.17, 1552.4, -2.48e-5, 0.0, math.nan)
    ] == [
        "0.00123",
        "96.0",
        "0.170",
        "1,550",
        "-2.48e-05",
        "0",
        "n/a",
    ]
    assert [paired.fmt_p(p) for p in (2.3e-5, 0.0386, math.nan)] == ["2.3e-05", "3.9e-02", "n/a"]


def test_the_benchmark_rows():
    rows = list(csv.DictReader(BENCHMARK.open(encoding="utf-8", newline="")))
    methods = ["no-ga", "paper", "qp", "route-ga"]
    table = paired.success_table(rows, methods=methods)
    assert [(r.group[0], r.runs) for r in table.rows] == [(m, 250) for m in methods]
    assert {r.group[0]: r.successes for r in table.rows}["route-ga"] == 250
    by_robot = paired.paired_by(rows, "no-ga", "route-ga", by=("robot",))
    assert [(r.group, r.success.pairs) for r in by_robot] == [(("tiago",), 50), (("wmm",), 200)]
    everything = paired.paired_tests(rows, "no-ga", "route-ga")
    s = everything.success
    assert s.pairs == 250 and s.a_only + s.b_only + s.both + s.neither == 250
    assert (s.a_only, s.b_only) == (0, 4) and s.pvalue == pytest.approx(2 / 2**4)
    for m in everything.measures:
        assert m.pairs + m.missing + m.not_both_succeeded == 250, m
        if m.pairs > 5:
            assert m.low <= m.median_diff <= m.high, m
            assert 0.0 <= m.pvalue <= 1.0, m
    assert measure(everything, "min_clearance_m").missing == 3  # scenes without obstacles
    assert measure(everything, "time_to_goal_s").not_both_succeeded == 4
    kinds = paired.success_table(rows, by=("kind", "method"), methods=["route-ga"])
    assert sorted(r.runs for r in kinds.rows) == [62, 62, 63, 63]
    lines = [
        *paired.markdown_success(table),
        "",
        *paired.markdown_mcnemar(by_robot, group=("robot",)),
        "",
        *paired.markdown_measures(by_robot, group=("robot",)),
        "",
        *paired.markdown_quantiles(
            paired.quantile_table(rows, ["min_manipulability_after_transient"], methods)
        ),
    ]
    print("\n".join(lines))
    header = paired.markdown_measures(by_robot, group=("robot",))
    assert len(header) == 2 + 2 * len(paired.DEFAULT_MEASURES)
    cells = {len(line.split(" | ")) for line in header}
    assert len(cells) == 1  # every row has the header's number of cells
    assert "| `route-ga` | 250 | 250 | 100 % | 98.5 to 100 % |" in paired.markdown_success(table)
    # the unpaired quantiles are numpy's of each method's column
    (q,) = paired.quantile_table(rows, ["min_manipulability_after_transient"], ["qp"], q=(0.1,))
    column = [float(r["min_manipulability_after_transient"]) for r in rows if r["method"] == "qp"]
    assert q.runs == 250 and q.quantiles == ((0.1, float(np.quantile(column, 0.1))),)


def test_the_report_tables_are_the_paired_results():
    """wmm.sweep.report's sections (report.md, docs/results.md) print paired's numbers: the
    headline's Wilson interval, the McNemar counts and p, each measure's median difference,
    interval and Wilcoxon p; a refused run counts as a failure of its scene's robot."""
    from wmm.sweep import report

    recs = []
    for i in range(12):
        recs += [
            record(i, "a", i < 10, min_manipulability_after_transient=0.10 + 0.01 * i),
            record(i, "b", i < 3, min_manipulability_after_transient=0.12 + 0.01 * i),
        ]
    recs.append(record(12, "a", True))
    recs.append(record(12, "b", None))  # refused before it started
    rows = csv_rows(recs)
    lines = report.sections(rows, ["a", "b"])
    assert lines[0] == "## Per robot and method"
    lo, hi = paired.wilson_interval(3, 13)
    assert any(
        ln.startswith(
            f"| wmm | `b` | 13 | 3 (23.1 %) | {paired.fmt_interval(100 * lo, 100 * hi, ' %')} |"
        )
        for ln in lines
    ), lines
    r = paired.paired_tests(rows, "a", "b")
    assert (r.success.a_only, r.success.b_only, r.success.neither) == (8, 0, 2)
    assert f"| `a` | `b` | 13 | 8 | 0 | 3 | 2 | {paired.fmt_p(r.success.pvalue)} |" in lines
    m = measure(r, "min_manipulability_after_transient")
    assert m.pairs == 12 and m.median_diff == pytest.approx(0.02)
    assert any(
        ln.startswith("| `a` | `b` | smallest arm manipulability")
        and ln.endswith(
            f"| {paired.fmt_number(m.median_diff)} | {paired.fmt_interval(m.low, m.high)} "
            f"| {paired.fmt_p(m.pvalue)} |"
        )
        for ln in lines
    ), lines
    assert "### Success per robot" not in lines  # one robot: the tables above are its own
