"""The behaviour ids that study records carry still describe the code
(``baselines.evaluation.behaviour_ids``).

A failure here means the evaluation, the PPO set-up or the shield now behaves differently from
the code the committed records were made with: give the id a new value (those records go stale
and rerun) and ``PROBES`` the new digest.
"""

from __future__ import annotations

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from baselines.evaluation import behaviour_ids as ids  # noqa: E402

torch.set_num_threads(1)


def _explain(name: str, got: str) -> str:
    pinned = "SHIELD_ID" if name == "shield" else "HARNESS_ID"
    return (
        f"the {name} probe gives {got}, the records were made with {ids.PROBES[name]}: the code "
        f"behaves differently, so give {pinned} a new value and PROBES[{name!r}] = {got!r}"
    )


def test_harness_probe_matches_the_records() -> None:
    got = ids.harness_probe()
    assert got == ids.PROBES["harness"], _explain("harness", got)


def test_training_probe_matches_the_records(tmp_path) -> None:
    got = ids.training_probe(tmp_path)
    assert got == ids.PROBES["training"], _explain("training", got)


def test_added_variants_probe_matches(tmp_path) -> None:
    got = ids.training_probe(tmp_path, ids.ADDED_POLICIES)
    assert got == ids.PROBES["training-added"], (
        f"the added variants' probe gives {got}, pinned {ids.PROBES['training-added']}: the "
        "belief or Lagrangian set-up behaves differently; change BELIEF_ENCODING or the "
        f"Lagrangian settings' defaults, and PROBES['training-added'] = {got!r}"
    )


@pytest.mark.slow
def test_shield_probe_matches_the_records() -> None:
    got = ids.shield_probe()
    assert got == ids.PROBES["shield"], _explain("shield", got)


def test_probe_digest_sees_a_changed_value() -> None:
    a = ids._digest({"x": [1.0, 2.0]})
    assert a == ids._digest({"x": [1.0, 2.0]})
    assert a != ids._digest({"x": [1.0, 2.000001]})
