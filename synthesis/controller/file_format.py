"""Saved controllers: a versioned JSON file with the model, its problem and the synthesis report.

The file names the problem it solves by the SHA-256 digest of the abstraction
(:meth:`FiniteSystem.digest`) and the LTL formula, so that a controller is never run on, or
verified against, an abstraction it was not synthesized for. A ``checksum`` over the rest of
the document catches accidental corruption. Files are written atomically: a temporary file in
the same directory is filled, flushed to disk and renamed over the target, so a reader sees the
old file or the new one, never half of one.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from synthesis.controller.mealy import MealyMachine

__all__ = [
    "FORMAT",
    "VERSION",
    "ControllerFile",
    "ControllerFileError",
    "document_checksum",
    "load_controller",
    "save_controller",
    "file_sha256",
    "write_json_atomic",
]

FORMAT = "abocd-controller"
VERSION = 1


class ControllerFileError(ValueError):
    """A controller file is missing, corrupt, of another format/version, or for another problem."""


@dataclass
class ControllerFile:
    """The contents of a controller file."""

    mealy: MealyMachine
    problem: dict[str, Any]
    system_digest: str
    formula: str
    report: dict[str, Any] = field(default_factory=dict)
    version: int = VERSION
    path: str | None = None


def _jsonable(obj: Any) -> Any:
    """numpy scalars/arrays and tuples to plain JSON values; non-finite floats to None."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating | float):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def document_checksum(doc: dict[str, Any]) -> str:
    """SHA-256 over the canonical JSON of ``doc`` without its ``checksum`` field."""
    body = {k: v for k, v in doc.items() if k != "checksum"}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def file_sha256(path: str | os.PathLike[str]) -> str:
    """SHA-256 of a file's bytes (the layout hash recorded in controller files)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 16), b""):
            h.update(chunk)
    return h.hexdigest()


def _mealy_to_doc(m: MealyMachine) -> dict[str, Any]:
    return {
        "n_states": int(m.n_states),
        "n_observations": int(m.n_observations),
        "initial": int(m.initial),
        "action": np.asarray(m.action, dtype=np.int64).tolist(),
        "next_state": np.asarray(m.next_state, dtype=np.int64).tolist(),
    }


def _dumps_compact_rows(doc: dict[str, Any]) -> str:
    """Indented JSON with each row of the model's tables on one line (readable, diffable)."""
    rows: list[str] = []
    shown = dict(doc)
    mealy = dict(doc["mealy"])
    for name in ("action", "next_state"):
        placeholders = []
        for row in mealy[name]:
            placeholders.append(f"@@row{len(rows)}@@")
            rows.append(json.dumps(row, separators=(",", ":")))
        mealy[name] = placeholders
    shown["mealy"] = mealy
    text = json.dumps(shown, indent=1, allow_nan=False)
    text = re.sub(r'"@@row(\d+)@@"', lambda mo: rows[int(mo.group(1))], text)
    return text + "\n"


def save_controller(
    path: str | os.PathLike[str],
    mealy: MealyMachine,
    *,
    problem_info: dict[str, Any],
    system_digest: str,
    formula: str,
    report: dict[str, Any] | None = None,
) -> Path:
    """Write a controller file atomically; returns its path.

    Everything is serialised before the target is touched; on any failure the temporary file
    is removed and an existing file at ``path`` is left as it was.
    """
    target = Path(path)
    doc: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "problem": _jsonable(dict(problem_info)),
        "system_digest": str(system_digest),
        "formula": str(formula),
        "mealy": _mealy_to_doc(mealy),
        "report": _jsonable(dict(report or {})),
    }
    try:
        doc["checksum"] = document_checksum(doc)
        text = _dumps_compact_rows(doc)
    except (TypeError, ValueError) as exc:
        raise ControllerFileError(f"cannot serialise the controller for {target}: {exc}") from exc
    _atomic_write_text(target, text)
    return target


def _atomic_write_text(target: Path, text: str) -> None:
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        raise ControllerFileError(f"directory {directory} of {target} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    try:
        # mkstemp creates 0600; give the file the mode a plain open() would (or the old file's)
        try:
            mode = target.stat().st_mode & 0o777
        except OSError:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    try:  # make the rename durable (best effort; not all platforms allow it)
        dfd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        with contextlib.suppress(OSError):
            os.fsync(dfd)
    finally:
        os.close(dfd)


def write_json_atomic(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as indented JSON atomically (numpy values converted, NaN/inf as null)."""
    target = Path(path)
    try:
        text = json.dumps(_jsonable(obj), indent=1, allow_nan=False) + "\n"
    except (TypeError, ValueError) as exc:
        raise ControllerFileError(f"cannot serialise JSON for {target}: {exc}") from exc
    _atomic_write_text(target, text)
    return target


# --- loading -----------------------------------------------------------------------------------


def _require(doc: dict[str, Any], key: str, kind: type | tuple[type, ...], where: str) -> Any:
    if key not in doc:
        raise ControllerFileError(f"{where}: missing field {key!r}")
    v = doc[key]
    bad_bool = isinstance(v, bool) and kind in (int, (int,))
    if not isinstance(v, kind) or bad_bool:
        names = kind.__name__ if isinstance(kind, type) else " or ".join(k.__name__ for k in kind)
        raise ControllerFileError(f"{where}: field {key!r} must be {names}, got {type(v).__name__}")
    return v


def _int_matrix(v: Any, rows: int, cols: int, name: str, where: str) -> np.ndarray:
    if not isinstance(v, list) or len(v) != rows:
        raise ControllerFileError(f"{where}: field 'mealy.{name}' must be a list of {rows} rows")
    for i, row in enumerate(v):
        if not isinstance(row, list) or len(row) != cols:
            raise ControllerFileError(
                f"{where}: field 'mealy.{name}' row {i} must be a list of {cols} integers"
            )
        if any(not isinstance(e, int) or isinstance(e, bool) for e in row):
            raise ControllerFileError(
                f"{where}: field 'mealy.{name}' row {i} holds a non-integer entry"
            )
    return np.asarray(v, dtype=np.int64).reshape(rows, cols)


def _mealy_from_doc(d: Any, where: str) -> MealyMachine:
    if not isinstance(d, dict):
        raise ControllerFileError(f"{where}: field 'mealy' must be an object")
    n = _require(d, "n_states", int, f"{where}: mealy")
    k = _require(d, "n_observations", int, f"{where}: mealy")
    z0 = _require(d, "initial", int, f"{where}: mealy")
    if n < 1 or k < 1:
        raise ControllerFileError(
            f"{where}: fields 'mealy.n_states' and 'mealy.n_observations' must be positive"
        )
    action = _int_matrix(d.get("action"), n, k, "action", where)
    nxt = _int_matrix(d.get("next_state"), n, k, "next_state", where)
    if np.any(action < -1) or np.any(nxt < -1):
        raise ControllerFileError(f"{where}: 'mealy' entries must be >= -1 (-1 = undefined)")
    try:
        return MealyMachine(n_states=n, n_observations=k, initial=z0, action=action, next_state=nxt)
    except ValueError as exc:
        raise ControllerFileError(f"{where}: field 'mealy' is inconsistent: {exc}") from None


def load_controller(
    path: str | os.PathLike[str],
    *,
    expected_digest: str | None = None,
    expected_formula: str | None = None,
    verify_checksum: bool = True,
) -> ControllerFile:
    """Read and validate a controller file.

    ``ControllerFileError`` names what is wrong: an unreadable or non-JSON file, another format
    or version, a missing or mistyped field, a checksum mismatch (edited or damaged file), or an
    abstraction digest / formula other than the expected one.
    """
    p = Path(path)
    where = str(p)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ControllerFileError(f"controller file {where} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ControllerFileError(f"cannot read controller file {where}: {exc}") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ControllerFileError(
            f"{where} is not valid JSON (truncated or corrupt?): {exc.msg} at line {exc.lineno} "
            f"column {exc.colno}"
        ) from None
    if not isinstance(doc, dict):
        raise ControllerFileError(f"{where}: a controller file holds a JSON object")
    fmt = doc.get("format")
    if fmt != FORMAT:
        raise ControllerFileError(
            f"{where}: field 'format' is {fmt!r}, expected {FORMAT!r} (not a controller file)"
        )
    version = _require(doc, "version", int, where)
    if version != VERSION:
        raise ControllerFileError(
            f"{where}: unsupported controller file version {version} (this build reads "
            f"version {VERSION})"
        )
    problem = _require(doc, "problem", dict, where)
    digest = _require(doc, "system_digest", str, where)
    formula = _require(doc, "formula", str, where)
    report = _require(doc, "report", dict, where)
    mealy = _mealy_from_doc(doc.get("mealy"), where)
    if verify_checksum:
        stored = _require(doc, "checksum", str, where)
        actual = document_checksum(doc)
        if stored != actual:
            raise ControllerFileError(
                f"{where}: checksum mismatch (the file was edited or damaged): stored {stored}, "
                f"computed {actual}"
            )
    if expected_digest is not None and digest != expected_digest:
        raise ControllerFileError(
            f"{where}: the controller was synthesized for abstraction {digest}, but the problem's "
            f"abstraction is {expected_digest} (different layout, parameters or abstraction code)"
        )
    if expected_formula is not None and formula != expected_formula:
        raise ControllerFileError(
            f"{where}: the controller is for formula {formula!r}, expected {expected_formula!r}"
        )
    return ControllerFile(
        mealy=mealy,
        problem=problem,
        system_digest=digest,
        formula=formula,
        report=report,
        version=version,
        path=where,
    )
