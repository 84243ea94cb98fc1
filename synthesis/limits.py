"""Wall-clock and memory limits that hold for a whole computation (:func:`run_limited`).

The computation runs in a forked child process: a memory cap (``RLIMIT_AS``) turns running out
of memory into a ``MemoryError`` there instead of the OOM killer, and at the deadline the child
is killed, wherever it is (inside Spot's determinization, a SAT call or numpy). The child
reports the stage it is in (:func:`set_stage`), so the verdict can say where it stopped; what
it prints goes to the same terminal or file (or, when the parent's ``sys.stdout`` /
``sys.stderr`` are not its file descriptors 1 / 2, as under a test's capture, is forwarded).
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing as mp
import os
import re
import resource
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

__all__ = [
    "Limited",
    "default_max_memory",
    "format_bytes",
    "parse_memory",
    "run_limited",
    "set_stage",
]

_CHILD: dict[str, Any] = {}  # in a limited child: the pipe to the parent and its lock


@dataclass
class Limited:
    """The outcome of :func:`run_limited`.

    ``status``: ``"ok"`` (``value`` is the result), ``"error"`` (``error`` was raised),
    ``"timeout"``, ``"memory"`` (a ``MemoryError`` under the cap) or ``"died"`` (the child
    ended without an answer, ``detail`` says how). ``stage``: the last :func:`set_stage`.
    """

    status: str
    value: Any = None
    error: BaseException | None = None
    stage: str | None = None
    seconds: float = 0.0
    detail: str = ""
    peak_bytes: int = 0


def _send(kind: str, payload: Any) -> None:
    conn = _CHILD.get("conn")
    if conn is None:
        return
    # (the parent may be gone: then there is nothing to report to)
    with _CHILD["lock"], contextlib.suppress(BrokenPipeError, OSError):
        conn.send((kind, payload))


def set_stage(name: str) -> None:
    """Tell the parent of a limited computation which stage runs now (no-op elsewhere)."""
    _send("stage", str(name))


class _PipeWriter:
    """A text stream that forwards what the child prints to the parent's stream ``name``."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.encoding = "utf-8"

    def write(self, text: str) -> int:
        if text:
            _send(self.name, text)
        return len(text)

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return False


def default_max_memory() -> int:
    """The default memory cap: 60 % of the machine's memory, at most 8 GiB."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        total = 8 << 30
    return int(min(8 << 30, 0.6 * total))


_UNITS = {"": 1, "b": 1, "k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}


def parse_memory(text: str) -> int:
    """``"8G"``, ``"500M"``, ``"1.5g"``, ``"4096"`` (bytes) -> bytes; ``ValueError`` otherwise."""
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*([kmgtb]?)i?b?\s*", str(text).lower())
    if not m:
        raise ValueError(f"memory size {text!r}: expected a number with K, M, G or T (e.g. 8G)")
    value = float(m.group(1)) * _UNITS[m.group(2)]
    if not math.isfinite(value) or value < 64 << 20:
        raise ValueError(f"memory size {text!r}: at least 64M")
    return int(value)


def format_bytes(n: float) -> str:
    """A byte count for messages: ``12.5 GiB``, ``300 MiB``."""
    for unit, size in (("TiB", 1 << 40), ("GiB", 1 << 30), ("MiB", 1 << 20)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} B"


def _on_fd(stream: Any, fd: int) -> bool:
    """Does ``stream`` write to file descriptor ``fd`` (the child can then write itself)?"""
    try:
        return stream.fileno() == fd
    except (AttributeError, OSError, ValueError):
        return False


def _child(conn: Any, fn: Callable[..., Any], args: tuple, kwargs: dict, cap: int | None) -> None:
    _CHILD["conn"], _CHILD["lock"] = conn, threading.Lock()
    # streams that are the process's own stdout / stderr stay (terminals keep their progress
    # bars); others (a test's capture buffer) are forwarded to the parent's
    if not _on_fd(sys.stdout, 1):
        sys.stdout = _PipeWriter("out")  # type: ignore[assignment]
    if not _on_fd(sys.stderr, 2):
        sys.stderr = _PipeWriter("err")  # type: ignore[assignment]
    if cap is not None:
        _, hard = resource.getrlimit(resource.RLIMIT_AS)
        soft = cap if hard == resource.RLIM_INFINITY else min(cap, hard)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
        threading.Thread(target=_report_size, daemon=True).start()
    try:
        value = fn(*args, **kwargs)
    except MemoryError:
        _send("memory", None)
        return
    except BaseException as exc:  # noqa: BLE001 - everything goes back to the parent
        if cap is not None and _near_cap(cap):  # C code failing to allocate (SystemError, ...)
            _send("memory", None)
            return
        try:
            import pickle

            pickle.dumps(exc)
            _send("error", exc)
        except Exception:  # noqa: BLE001 - an exception that does not pickle
            _send("error", RuntimeError(f"{type(exc).__name__}: {exc}"))
        return
    try:
        _send("ok", value)
    except MemoryError:
        _send("memory", None)


def _address_space() -> int:
    """This process's address space in bytes (0 where /proc is not available)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as fh:
            return int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def _near(size: int, cap: int) -> bool:
    """Within 256 MiB (or 10 %) of ``cap``?"""
    return size > cap - max(256 << 20, cap // 10)


def _near_cap(cap: int) -> bool:
    return _near(_address_space(), cap)


def _report_size(period: float = 0.1) -> None:
    """Child: send the address space size to the parent every ``period`` seconds (so that a
    child killed by native code out of memory is still recognised)."""
    while True:
        _send("size", _address_space())
        time.sleep(period)


def run_limited(
    fn: Callable[..., Any],
    *args: Any,
    timeout: float | None = None,
    max_memory: int | None = None,
    **kwargs: Any,
) -> Limited:
    """Run ``fn(*args, **kwargs)`` in a forked child, killed after ``timeout`` seconds, with its
    address space capped at ``max_memory`` bytes; ``fn``'s result must pickle."""
    ctx = mp.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    t0 = time.perf_counter()
    proc = ctx.Process(target=_child, args=(send, fn, args, kwargs, max_memory))
    proc.start()
    send.close()
    deadline = None if timeout is None else t0 + timeout
    out = Limited("died")
    try:
        while True:
            wait = 0.5 if deadline is None else max(0.0, min(0.5, deadline - time.perf_counter()))
            if recv.poll(wait):
                try:
                    kind, payload = recv.recv()
                except (EOFError, OSError):
                    break
                if kind == "stage":
                    out.stage = payload
                elif kind == "size":
                    out.peak_bytes = max(out.peak_bytes, int(payload))
                elif kind in ("out", "err"):
                    (sys.stdout if kind == "out" else sys.stderr).write(payload)
                elif kind == "ok":
                    out.status, out.value = "ok", payload
                    break
                elif kind == "error":
                    out.status, out.error = "error", payload
                    break
                elif kind == "memory":
                    out.status = "memory"
                    break
            elif deadline is not None and time.perf_counter() >= deadline:
                out.status = "timeout"
                break
            elif not proc.is_alive() and not recv.poll(0):
                break
    finally:
        if out.status in ("ok", "error", "memory"):
            proc.join(5.0)
        if proc.is_alive():
            proc.kill()
        proc.join()
        recv.close()
    out.seconds = time.perf_counter() - t0
    if out.status == "died":
        code = proc.exitcode
        out.detail = f"exit code {code}" if code is None or code >= 0 else f"signal {-code}"
        if max_memory is not None and _near(out.peak_bytes, max_memory):
            out.status = "memory"  # native code ran out of memory under the cap and exited
            out.detail += f" at {format_bytes(out.peak_bytes)} of {format_bytes(max_memory)}"
        elif max_memory is not None and code is not None and code < 0:
            out.detail += " (possibly the memory limit)"
    return out


def wait_with_deadline(proc: Any, deadline: float, poll: float = 0.2) -> tuple[int, Any, bool]:
    """Wait for the child process ``proc`` (a ``subprocess.Popen``) until ``deadline``
    (``time.perf_counter()``), killing it past that. Returns ``(exit code, rusage of the
    child, killed)``: ``ru_maxrss`` is the child's peak resident set (its own tree)."""
    killed = False
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        if time.perf_counter() > deadline:
            proc.kill()
            killed = True
            pid, status, usage = os.wait4(proc.pid, 0)
            break
        time.sleep(poll)
    code = os.waitstatus_to_exitcode(status)
    proc.returncode = code
    return code, usage, killed
