"""Seed-level tests of the study (``baselines.evaluation.study.stats``): counts, Fisher
p-values, pairing."""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np
import pytest

from baselines.evaluation.rows import PolicyRow, SeedStats
from baselines.evaluation.study.stats import (
    LEARNED_AT,
    SeedComparison,
    compare_rows,
    comparisons_markdown,
    fisher_p,
    holm,
    learned_count,
    seed_rates,
)


def _row(rates: list[float], kind: str = "learned") -> PolicyRow:
    per_seed = [{"satisfaction_rate": r} for r in rates]
    stats = SeedStats({}, {}, {}, {}, 0, 0, per_seed) if rates else None
    return PolicyRow(kind, False, "colour", evaluation=stats)


@dataclass
class _Rows:
    env_id: str
    policies: dict[str, PolicyRow]


def _result(**rows: PolicyRow) -> _Rows:
    return _Rows("ABoCD-Tiles-v0", {k.replace("_", "-"): v for k, v in rows.items()})


def test_learned_count_uses_the_threshold() -> None:
    assert learned_count([0.9, 0.899, 1.0, 0.0]) == 2
    assert learned_count([0.5, 0.6], threshold=0.5) == 2


def test_fisher_p_matches_the_hypergeometric_tail() -> None:
    # all of n against none of n: two tables are as extreme, each with probability 1/C(2n, n)
    for n in (3, 4, 5):
        assert fisher_p(n, n, 0, n) == pytest.approx(2 / comb(2 * n, n))
    assert fisher_p(5, 5, 5, 5) == pytest.approx(1.0)
    assert fisher_p(4, 5, 1, 5) > 0.05  # 4 of 5 against 1 of 5 is not a difference at 5 %
    with pytest.raises(ValueError, match="out of range"):
        fisher_p(6, 5, 0, 5)


def test_default_pairs_compare_with_the_matching_fullstate_row() -> None:
    res = _result(
        certified=_row([1.0], kind="certified"),
        ppo_fullstate=_row([1.0] * 5),
        ppo_mlp=_row([0.0] * 5),
        ppo_framestack=_row([0.0, 0.95, 0.0, 0.0, 0.0]),
        **{"ppo_mlp+shaping": _row([0.0] * 4), "ppo_fullstate+shaping": _row([1.0, 1.0, 0.2, 1.0])},
        ppo_shielded=_row([0.98, 1.0, 0.97, 1.0, 0.99]),
        ppo_lstm=_row([]),  # not run yet: left out
        random=_row([0.0], kind="random"),
    )
    comps = {(c.row, c.reference): c for c in compare_rows(res)}
    assert set(comps) == {
        ("ppo-mlp", "ppo-fullstate"),
        ("ppo-framestack", "ppo-fullstate"),
        ("ppo-mlp+shaping", "ppo-fullstate+shaping"),
        ("ppo-shielded", "ppo-fullstate"),
        ("ppo-shielded", "ppo-mlp"),
    }
    mlp = comps["ppo-mlp", "ppo-fullstate"]
    assert (mlp.learned, mlp.seeds, mlp.reference_learned, mlp.reference_seeds) == (0, 5, 5, 5)
    assert mlp.p_value == pytest.approx(2 / 252)
    fs = comps["ppo-framestack", "ppo-fullstate"]
    assert fs.learned == 1 and fs.p_value == pytest.approx(fisher_p(1, 5, 5, 5))
    shaped = comps["ppo-mlp+shaping", "ppo-fullstate+shaping"]
    assert (shaped.learned, shaped.reference_learned, shaped.seeds) == (0, 3, 4)
    assert comps["ppo-shielded", "ppo-fullstate"].p_value == pytest.approx(1.0)
    md = comparisons_markdown(list(comps.values()))
    line = next(x for x in md.splitlines() if x.startswith("| ppo-framestack |"))
    assert "0 / 95 / 0 / 0 / 0 %" in line and "1 of 5" in line and "0.0476" in line


def test_unknown_row_in_pairs_is_named() -> None:
    res = _result(ppo_mlp=_row([0.0]))
    with pytest.raises(KeyError, match="ppo-nope"):
        compare_rows(res, pairs=[("ppo-mlp", "ppo-nope")])
    assert seed_rates(res.policies["ppo-mlp"]) == [0.0]


def test_per_seed_rates_do_not_round_to_a_bound_they_miss() -> None:
    comp = SeedComparison("ppo-shielded", "ppo-mlp", (0.995, 1.0), (0.004, 0.0), LEARNED_AT, 1.0)
    line = comparisons_markdown([comp]).splitlines()[-1]
    assert "99.5 / 100 %" in line and "0.4 / 0 %" in line


def test_holm_on_a_hand_computed_example() -> None:
    # sorted: 0.005 x 4 = 0.02, 0.01 x 3 = 0.03, 0.03 x 2 = 0.06, 0.04 x 1 = 0.04 -> 0.06
    assert holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])  # capped at 1
    assert holm([]) == []
    # the study's 9 tests: 2/252 adjusted by 9
    assert min(holm([2 / 252] * 5 + [0.0476] * 3 + [1.0])) == pytest.approx(9 * 2 / 252)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        holm([0.2, 1.2])


def test_holm_agrees_with_statsmodels() -> None:
    multitest = pytest.importorskip("statsmodels.stats.multitest")
    rng = np.random.default_rng(4)
    for m in (1, 3, 9, 20):
        p = rng.uniform(0, 0.2, m).tolist()
        assert holm(p) == pytest.approx(multitest.multipletests(p, method="holm")[1].tolist())


def test_compare_rows_adjusts_over_the_family() -> None:
    res = _result(
        ppo_fullstate=_row([1.0] * 5),
        ppo_mlp=_row([0.0] * 5),
        ppo_framestack=_row([0.0] * 5),
        ppo_lstm=_row([1.0, 0.0, 0.0, 0.0, 0.0]),
    )
    comps = compare_rows(res)
    assert [c.p_holm for c in comps] == pytest.approx(holm([c.p_value for c in comps]))
    mlp = next(c for c in comps if c.row == "ppo-mlp")
    assert mlp.p_holm == pytest.approx(3 * 2 / 252)
    line = next(x for x in comparisons_markdown(comps).splitlines() if x.startswith("| ppo-mlp"))
    assert line.endswith(f"| {2 / 252:.3g} | {3 * 2 / 252:.3g} |")
    assert "adjusted over the 3 tests" in comparisons_markdown(comps)


def test_a_floor_whose_rows_are_all_shaped_pairs_them_with_each_other() -> None:
    """PaperTiles' study has only shaped rows: each meets the shaped full-state row, and the
    shield and the knowledge set meet the shaped memoryless row."""
    shaped = {
        "ppo_fullstate+shaping": _row([1.0, 1.0, 1.0, 0.0, 0.0]),
        "ppo_mlp+shaping": _row([0.0] * 5),
        "ppo_belief+shaping": _row([1.0, 0.99, 0.87, 1.0, 1.0]),
        "ppo_shielded+shaping": _row([1.0] * 5),
    }
    comps = {(c.row, c.reference): c for c in compare_rows(_result(**shaped))}
    assert set(comps) == {
        ("ppo-mlp+shaping", "ppo-fullstate+shaping"),
        ("ppo-belief+shaping", "ppo-fullstate+shaping"),
        ("ppo-shielded+shaping", "ppo-fullstate+shaping"),
        ("ppo-shielded+shaping", "ppo-mlp+shaping"),
        ("ppo-belief+shaping", "ppo-mlp+shaping"),
    }
    belief = comps["ppo-belief+shaping", "ppo-mlp+shaping"]
    assert (belief.learned, belief.reference_learned) == (4, 0)
    assert belief.p_value == pytest.approx(fisher_p(4, 5, 0, 5))
