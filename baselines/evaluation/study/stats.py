"""Seed-level tests for the study: does a row learn on more training seeds than another?

The unit of replication of a learned row is its training seed: the evaluation episodes of one
trained policy are not independent draws of "what PPO learns", so a test over the pooled
episodes would overstate the evidence (with 200 episodes per seed, one lucky seed looks like
200 successes). Here every training seed counts once: a seed *learned* when its deterministic
satisfaction rate is at least :data:`LEARNED_AT`, and two rows are compared by Fisher's exact
test (``scipy.stats.fisher_exact``, two-sided) on their learned / not-learned seed counts.

With 5 seeds against 5 the smallest two-sided p-value there is is 2/252 (about 0.008): five
of five against none of five. With fewer seeds a difference cannot reach p < 0.05 at all
(4 against 4: 2/70, about 0.029; 3 against 3: 0.1), which is why the study plans 5 seeds.

The comparisons of one environment are one family of tests: :func:`compare_rows` adds the
Holm-Bonferroni adjusted p-value of each (:func:`holm`), which controls the chance of any false
rejection among them. With 9 comparisons the smallest adjusted p is 9 x 2/252 (about 0.071), so
no single comparison of 5 seeds against 5 is significant at 5 % after the correction.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Protocol

from baselines.agents.ppo import SHAPED, split_variant
from baselines.evaluation.formatting import fmt_pct
from baselines.evaluation.rows import PolicyRow

LEARNED_AT = 0.9
"""A training seed *learned* the task when its deterministic satisfaction rate reaches this."""

REFERENCE = "ppo-fullstate"
"""The sanity row every colour-only row is compared with (same PPO, same budget, true state)."""


@dataclass(frozen=True)
class SeedComparison:
    """``row`` against ``reference``: learned seeds of each and Fisher's exact p (two-sided)."""

    row: str
    reference: str
    rates: tuple[float, ...]
    reference_rates: tuple[float, ...]
    threshold: float
    p_value: float
    p_holm: float | None = None
    """Holm-adjusted over the comparisons it was computed with (``None``: not adjusted)."""

    @property
    def learned(self) -> int:
        return learned_count(self.rates, self.threshold)

    @property
    def seeds(self) -> int:
        return len(self.rates)

    @property
    def reference_learned(self) -> int:
        return learned_count(self.reference_rates, self.threshold)

    @property
    def reference_seeds(self) -> int:
        return len(self.reference_rates)


class Rows(Protocol):
    """The rows of a study (:class:`baselines.evaluation.study.result.StudyResult`)."""

    env_id: str
    policies: Mapping[str, PolicyRow]


def seed_rates(row: PolicyRow) -> list[float]:
    """The deterministic satisfaction rate of each finished training seed of a study row."""
    return row.evaluation.rates if row.evaluation else []


def learned_count(rates: Sequence[float], threshold: float = LEARNED_AT) -> int:
    """How many of the seeds' rates reach ``threshold``."""
    return sum(r >= threshold for r in rates)


def fisher_p(a_yes: int, a_n: int, b_yes: int, b_n: int) -> float:
    """Two-sided Fisher exact p-value of the 2x2 table [[a_yes, a_n - a_yes], [b_yes, ...]]."""
    from scipy.stats import fisher_exact

    if not (0 <= a_yes <= a_n and 0 <= b_yes <= b_n):
        raise ValueError(f"counts out of range: {a_yes} of {a_n}, {b_yes} of {b_n}")
    return float(fisher_exact([[a_yes, a_n - a_yes], [b_yes, b_n - b_yes]])[1])


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm-Bonferroni adjusted p-values, in the order given: the i-th smallest of m p-values
    is multiplied by m - i + 1 (i from 1), made non-decreasing in that order, capped at 1."""
    m = len(p_values)
    for p in p_values:
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"p-values must lie in [0, 1], got {p}")
    adjusted = [0.0] * m
    running = 0.0
    for rank, i in enumerate(sorted(range(m), key=lambda j: p_values[j])):
        running = max(running, min(1.0, (m - rank) * p_values[i]))
        adjusted[i] = running
    return adjusted


STRUCTURAL_PAIRS = (
    ("ppo-shielded", "ppo-mlp"),  # what the shield adds
    ("ppo-belief", "ppo-mlp"),  # what the knowledge set adds
    ("ppo-shielded-mlp", "ppo-shielded"),  # what the history adds
)
"""The seed-level comparisons besides each row against the full-state row: (row, reference)."""


def compare_rows(
    result: Rows,
    pairs: Sequence[tuple[str, str]] | None = None,
    threshold: float = LEARNED_AT,
) -> list[SeedComparison]:
    """Seed-level comparisons of the learned rows of a study ``result``
    (:func:`baselines.evaluation.study.result.study_result`).

    ``pairs`` are ``(row, reference)``; by default every learned row against the full-state row
    trained the same way (the cost of seeing less than the state: a shaped row against the
    shaped full-state row where there is one), and the shielded row against the plain
    colour-only mlp row (what the shield adds) and the shielded row without its history against
    the shielded row (what the history adds), and the belief row against the mlp row (what the
    knowledge set adds) (:data:`STRUCTURAL_PAIRS`, between the shaped rows as well on a floor
    whose rows are shaped). A pair is left out while either row has no finished seed.
    ``p_holm`` is Holm-adjusted over the comparisons returned (one family).
    """
    rows = result.policies
    if pairs is None:
        pairs = []
        shaped_ref = REFERENCE + SHAPED
        for n, r in rows.items():
            if r.kind != "learned" or n.startswith(REFERENCE):
                continue
            shaped = split_variant(n.removeprefix("ppo-"))[1]
            ref = shaped_ref if shaped and shaped_ref in rows else REFERENCE
            if ref in rows:
                pairs.append((n, ref))
        for suffix in ("", SHAPED):  # a floor whose rows are all shaped pairs the shaped ones
            for row, ref in STRUCTURAL_PAIRS:
                if row + suffix in rows and ref + suffix in rows:
                    pairs.append((row + suffix, ref + suffix))
    out = []
    for name, ref in pairs:
        if name not in rows or ref not in rows:
            raise KeyError(
                f"no row {name if name not in rows else ref!r} in the study of {result.env_id}"
            )
        a, b = seed_rates(rows[name]), seed_rates(rows[ref])
        if not a or not b:
            continue
        ka, kb = learned_count(a, threshold), learned_count(b, threshold)
        out.append(
            SeedComparison(
                name, ref, tuple(a), tuple(b), threshold, fisher_p(ka, len(a), kb, len(b))
            )
        )
    adjusted = holm([c.p_value for c in out])
    return [replace(c, p_holm=q) for c, q in zip(out, adjusted, strict=True)]


def _rates(rates: Sequence[float]) -> str:
    return " / ".join(fmt_pct(r) for r in rates) + " %"


def comparisons_markdown(comps: Sequence[SeedComparison]) -> str:
    """The comparisons (of one threshold) as a Markdown section: one line of method, a table."""
    threshold = comps[0].threshold if comps else LEARNED_AT
    lines = [
        f"Seed-level tests: a training seed *learned* when its deterministic satisfaction "
        f"is >= {100 * threshold:.0f} %; each seed counts once; p = Fisher's exact test, "
        "two-sided, on learned / not-learned seeds (with 5 seeds against 5 the smallest "
        f"possible p is 0.008); p (Holm) = Holm-Bonferroni adjusted over the {len(comps)} "
        f"test{'s' if len(comps) != 1 else ''} of this environment.",
        "",
        "| row | per-seed satisfaction (det.) | learned seeds | against | its per-seed "
        "satisfaction | its learned seeds | p (raw) | p (Holm) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in comps:
        q = "-" if c.p_holm is None else f"{c.p_holm:.3g}"
        lines.append(
            f"| {c.row} | {_rates(c.rates)} | {c.learned} of {c.seeds} | "
            f"{c.reference} | {_rates(c.reference_rates)} | "
            f"{c.reference_learned} of {c.reference_seeds} | {c.p_value:.3g} | {q} |"
        )
    return "\n".join(lines) + "\n"


__all__ = [
    "LEARNED_AT",
    "REFERENCE",
    "Rows",
    "STRUCTURAL_PAIRS",
    "SeedComparison",
    "compare_rows",
    "comparisons_markdown",
    "fisher_p",
    "holm",
    "learned_count",
    "seed_rates",
]
