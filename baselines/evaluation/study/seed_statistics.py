"""Statistics over training seeds as rliable computes them: IQM and mean with stratified
bootstrap intervals, and performance profiles.

The unit of replication of a learned row is its training seed (see
:mod:`baselines.evaluation.study.stats`): a row's score is the list of its seeds' satisfaction
rates, one number per trained policy. :func:`seed_estimates` gives the interquartile mean
(``rliable.metrics.aggregate_iqm``: the mean of the middle half, 25 % cut at each end) and the
mean (``rliable.metrics.aggregate_mean``) of those rates with 95 % percentile intervals from
``rliable.library.get_interval_estimates``: a stratified bootstrap over the seeds (one task, so
the strata are the seeds of that one environment), :data:`BOOTSTRAP_REPS` resamples.
:func:`performance_profiles` gives rliable's score distributions (the share of seeds whose rate
exceeds tau) with :data:`PROFILE_REPS` resamples.

rliable 1.2 draws its resampling indices from NumPy's *global* generator
(``np.random.choice``), whatever ``random_state`` it is given; every computation here therefore
runs under :func:`seeded_numpy` (:data:`BOOTSTRAP_SEED`), which sets the global state and puts
the caller's back afterwards, so that the same rates give the same intervals in any process.

When every seed of a row has the same rate, every resample is that rate: its estimates and
profile are computed without resampling (the same result, without the seconds a bootstrap
takes).

A bootstrap over 5 seeds cannot reach outside the seeds' range: all five at 0 % give [0-0],
which says that every seed failed, not that the rate is known to be 0. Intervals from this
few seeds are known to be too narrow; they are a summary of the seeds, the seed-level tests
(:mod:`baselines.evaluation.study.stats`) are the inference.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

BOOTSTRAP_REPS = 10_000
"""Bootstrap resamples of the seeds for the IQM and mean intervals (rliable's default is
50,000: 9 s per row here, against 1.4 s at 10,000; on the committed records the bounds of the
two agree to 0.2 percentage points)."""
PROFILE_REPS = 2_000
"""Bootstrap resamples for the performance profiles' bands (rliable's default)."""
BOOTSTRAP_SEED = 0
"""The seed of NumPy's global generator while rliable resamples."""
CONFIDENCE = 0.95
"""Coverage of every interval."""
METHOD = "percentile"
"""rliable's bootstrap interval method."""
TAUS = np.linspace(0.0, 1.0, 101)
"""The thresholds of a performance profile (a satisfaction rate)."""


@contextmanager
def seeded_numpy(seed: int = BOOTSTRAP_SEED) -> Iterator[None]:
    """NumPy's global generator seeded with ``seed`` inside the block, the caller's state back
    after it (rliable resamples with ``np.random.choice``)."""
    saved = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(saved)


@dataclass(frozen=True)
class Estimate:
    """A point estimate and its interval."""

    point: float
    low: float
    high: float

    def contains(self, x: float) -> bool:
        return self.low - 1e-12 <= x <= self.high + 1e-12


@dataclass(frozen=True)
class SeedEstimates:
    """The IQM and the mean of one row's per-seed rates, each with its bootstrap interval."""

    n_seeds: int
    iqm: Estimate
    mean: Estimate
    reps: int
    seed: int


def _scores(rates: Sequence[float]) -> np.ndarray:
    """Rates as rliable's score matrix: one run per seed, one task."""
    x = np.asarray(rates, dtype=float).reshape(-1, 1)
    if x.size == 0:
        raise ValueError("no seeds to estimate over")
    if not np.all((x >= 0) & (x <= 1)):
        raise ValueError(f"rates must lie in [0, 1], got {list(rates)}")
    return x


def _iqm_and_mean(scores: np.ndarray) -> np.ndarray:
    from rliable import metrics

    return np.array([metrics.aggregate_iqm(scores), metrics.aggregate_mean(scores)])


def seed_estimates(
    rates: Sequence[float], *, reps: int = BOOTSTRAP_REPS, seed: int = BOOTSTRAP_SEED
) -> SeedEstimates:
    """IQM and mean of ``rates`` (one per training seed, in [0, 1]) with 95 % stratified
    bootstrap intervals over the seeds (rliable, percentile method). With one seed there is
    nothing to resample: both intervals are that seed's rate."""
    scores = _scores(rates)
    if np.all(scores == scores[0, 0]):  # one seed, or all alike: every resample is the same
        v = float(scores[0, 0])
        e = Estimate(v, v, v)
        return SeedEstimates(len(scores), e, e, reps, seed)
    from rliable import library

    with seeded_numpy(seed):
        points, intervals = library.get_interval_estimates(
            {"row": scores},
            _iqm_and_mean,
            method=METHOD,
            reps=reps,
            confidence_interval_size=CONFIDENCE,
        )
    p, ci = points["row"], np.asarray(intervals["row"])
    iqm = Estimate(float(p[0]), float(ci[0, 0]), float(ci[1, 0]))
    mean = Estimate(float(p[1]), float(ci[0, 1]), float(ci[1, 1]))
    return SeedEstimates(len(scores), iqm, mean, reps, seed)


@dataclass(frozen=True)
class Profiles:
    """Performance profiles: per row, the share of its seeds whose rate exceeds each tau, and
    the 95 % bootstrap band (``low``, ``high``)."""

    taus: np.ndarray
    profiles: dict[str, np.ndarray]
    low: dict[str, np.ndarray]
    high: dict[str, np.ndarray]
    reps: int
    seed: int


def performance_profiles(
    rates: Mapping[str, Sequence[float]],
    *,
    taus: np.ndarray = TAUS,
    reps: int = PROFILE_REPS,
    seed: int = BOOTSTRAP_SEED,
) -> Profiles:
    """rliable's performance profiles (score distributions,
    ``rliable.library.create_performance_profile``) of the rows' per-seed rates, with bands
    from a stratified bootstrap over the seeds."""
    from rliable import library

    taus = np.asarray(taus, dtype=float)
    scores = {name: _scores(r) for name, r in rates.items()}
    varied = {k: v for k, v in scores.items() if not np.all(v == v[0, 0])}
    profiles: dict[str, np.ndarray] = {}
    low: dict[str, np.ndarray] = {}
    high: dict[str, np.ndarray] = {}
    if varied:
        with seeded_numpy(seed):
            got, cis = library.create_performance_profile(
                varied, taus, method=METHOD, reps=reps, confidence_interval_size=CONFIDENCE
            )
        for k in varied:
            profiles[k] = np.asarray(got[k], dtype=float)
            low[k], high[k] = (np.asarray(b, dtype=float) for b in cis[k])
    for k, v in scores.items():
        if k not in varied:  # all seeds alike: the profile is a step, its band has no width
            profiles[k] = low[k] = high[k] = (v[0, 0] > taus).astype(float)
    order = list(scores)
    return Profiles(
        taus,
        {k: profiles[k] for k in order},
        {k: low[k] for k in order},
        {k: high[k] for k in order},
        reps,
        seed,
    )


def settings_line(reps: int = BOOTSTRAP_REPS, seed: int = BOOTSTRAP_SEED) -> str:
    """How the intervals were computed, in one sentence for a table's legend."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        name = f"rliable {version('rliable')}"
    except PackageNotFoundError:  # pragma: no cover - imported from a source tree
        name = "rliable"
    return (
        f"{name}: 95 % {METHOD} intervals from a stratified "
        f"bootstrap over the training seeds, {reps:,} resamples, NumPy global seed {seed}"
    )


__all__ = [
    "BOOTSTRAP_REPS",
    "BOOTSTRAP_SEED",
    "CONFIDENCE",
    "METHOD",
    "PROFILE_REPS",
    "TAUS",
    "Estimate",
    "Profiles",
    "SeedEstimates",
    "performance_profiles",
    "seed_estimates",
    "seeded_numpy",
    "settings_line",
]
