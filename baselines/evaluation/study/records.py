"""Study records on disk: one JSON file per finished run (schema ``abocd.study-run/1``).

A record (``DIR/<env id>/<run name>.json``) holds the run's hyperparameters, steps, wall time,
machine load, both evaluation summaries and samples of the training-cost curve, never the model
weights. It is written atomically (:func:`baselines.evaluation.files.write_atomic`); a record
that cannot be read, is half written, of another schema or lacks a key is refused with a
message naming the file.

An evaluation summary may carry (:meth:`baselines.evaluation.metrics.EvalMetrics.
record_summary`) how its actions were chosen (``"sampling"``: ``"deterministic"`` or
``"seeded per episode"``) and its episodes one by one (``"per_episode"``: equal-length arrays
of :data:`PER_EPISODE_FIELDS`), from which :func:`satisfied_at` recomputes satisfaction at any
number of cycles. Records made before these keys existed lack them and stay valid: their sampled
evaluations read as :data:`SAMPLING_UNSEEDED`.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from baselines.evaluation.metrics import (
    PER_EPISODE_FIELDS,
    SAMPLING_DETERMINISTIC,
    SAMPLING_SEEDED,
    SAMPLING_UNSEEDED,
)
from baselines.evaluation.study.plan import Run

RECORD_SCHEMA = "abocd.study-run/1"
RECORD_KEYS = (
    "schema",
    "env_id",
    "row",
    "variant",
    "seed",
    "kind",
    "digest",
    "settings",
    "eval",
    "wall_time_s",
    "load_avg",
    "machine",
    "finished_utc",
)
CONTROLLER_FILE = "certified-controller.json"
"""The committed copy of a small controller file, beside the records (not a record)."""


class RecordError(ValueError):
    """A study record that cannot be used (unreadable, half-written, wrong schema or keys)."""


def read_record(path: Path) -> dict[str, Any]:
    """The record at ``path`` (its JSON document); :class:`RecordError` naming the file and the
    problem when it is unreadable, half-written, of another schema or lacks a key."""
    try:
        text = Path(path).read_text()
    except OSError as err:
        raise RecordError(f"{path}: cannot read the study record ({err})") from None
    try:
        doc = json.loads(text)
    except ValueError as err:
        raise RecordError(
            f"{path}: not valid JSON, a corrupt or half-written study record ({err})"
        ) from None
    if not isinstance(doc, dict) or doc.get("schema") != RECORD_SCHEMA:
        got = doc.get("schema") if isinstance(doc, dict) else type(doc).__name__
        raise RecordError(
            f"{path}: not a study record (schema {got!r}, expected {RECORD_SCHEMA!r})"
        )
    missing = [k for k in RECORD_KEYS if k not in doc]
    if missing:
        raise RecordError(f"{path}: incomplete study record, missing {', '.join(missing)}")
    if doc.get("available", True) and "deterministic" not in doc["eval"]:
        raise RecordError(f"{path}: incomplete study record, no deterministic evaluation")
    for mode, summary in doc["eval"].items():
        problem = _per_episode_problem(summary)
        if problem:
            raise RecordError(f"{path}: the {mode} evaluation's per-episode arrays {problem}")
    return doc


def _per_episode_problem(summary: Mapping[str, Any]) -> str | None:
    """What is wrong with a summary's per-episode arrays (``None``: fine, or none kept)."""
    arrays = summary.get("per_episode")
    if arrays is None:
        return None
    if not isinstance(arrays, Mapping):
        return "are not a mapping"
    missing = [k for k in PER_EPISODE_FIELDS if k not in arrays]
    if missing:
        return f"lack {', '.join(missing)}"
    n = summary.get("episodes")
    bad = [k for k in PER_EPISODE_FIELDS if len(arrays[k]) != n]
    if bad:
        return f"do not have one entry per episode ({n}): {', '.join(bad)}"
    return None


def sampling_of(summary: Mapping[str, Any], sampled: bool = True) -> str:
    """How an evaluation chose its actions: its ``"sampling"`` key, else (records made before
    the key existed) :data:`SAMPLING_UNSEEDED` for a ``sampled`` one and
    :data:`SAMPLING_DETERMINISTIC` for a deterministic one."""
    default = SAMPLING_UNSEEDED if sampled else SAMPLING_DETERMINISTIC
    return str(summary.get("sampling", default))


def per_episode_of(summary: Mapping[str, Any]) -> dict[str, list[Any]] | None:
    """The per-episode arrays of an evaluation summary (``None``: the record predates them)."""
    arrays = summary.get("per_episode")
    return None if arrays is None else {k: list(arrays[k]) for k in PER_EPISODE_FIELDS}


def satisfied_at(
    arrays: Mapping[str, list[Any]], k_cycles: int, max_violation_steps: int = 0
) -> list[bool]:
    """Each episode satisfied at another threshold: at most ``max_violation_steps`` violating
    steps, at least ``k_cycles`` cycles, not aborted (the harness's rule at ``0``)."""
    return [
        v <= max_violation_steps and c >= k_cycles and not a
        for v, c, a in zip(
            arrays["violation_steps"], arrays["cycles"], arrays["aborted"], strict=True
        )
    ]


def record_status(run: Run, root: Path, digest: str) -> tuple[str, str]:
    """``("done" | "missing" | "stale" | "corrupt", message)`` of the record of ``run``."""
    path = run.record_path(root)
    if not path.exists():
        return "missing", f"{run.name}: no record yet"
    try:
        doc = read_record(path)
    except RecordError as err:
        return "corrupt", f"refusing {err}; it will be rerun"
    if doc["digest"] != digest:
        return "stale", (
            f"{path}: recorded with digest {doc['digest']}, the current code and "
            f"settings give {digest}; it will be rerun"
        )
    return "done", f"{run.name}: record matches ({digest})"


def load_records(root: Path, env_id: str) -> tuple[dict[str, dict[str, Any]], list[str]]:
    """The valid records of ``env_id`` under ``root`` by run name, and one message per file
    refused."""
    out: dict[str, dict[str, Any]] = {}
    refused: list[str] = []
    folder = Path(root) / env_id
    for path in sorted(folder.glob("*.json")) if folder.exists() else []:
        if path.name == CONTROLLER_FILE:
            continue
        try:
            doc = read_record(path)
        except RecordError as err:
            refused.append(str(err))
            continue
        out[path.stem] = doc
    return out, refused


__all__ = [
    "CONTROLLER_FILE",
    "PER_EPISODE_FIELDS",
    "RECORD_KEYS",
    "RECORD_SCHEMA",
    "SAMPLING_DETERMINISTIC",
    "SAMPLING_SEEDED",
    "SAMPLING_UNSEEDED",
    "RecordError",
    "load_records",
    "per_episode_of",
    "read_record",
    "record_status",
    "sampling_of",
    "satisfied_at",
]
