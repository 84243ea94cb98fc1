"""Wall-clock and memory limits that hold for a whole computation.

:func:`start_limited` starts the computation in a child process and returns a
:class:`LimitedJob` at once (``poll``, ``wait``, ``kill``); :func:`run_limited` is the blocking
form. At the deadline the child is killed, wherever it is (inside Spot's determinization, a SAT
call or numpy).

The memory cap (``max_memory``) is on the child's *resident set* (``/proc/PID/statm``), what
``--max-memory 5G`` is read as: a thread of the child reads its resident set every 0.05 s and
stops the child at once (``os._exit``: also inside native code) beyond the cap, and the parent
reads it too whenever it polls (native code that holds the GIL starves that thread). The
verdict is ``"memory"`` with ``detail`` "resident set X reached the cap Y". Address space that
numpy, numba or Spot only reserve does not count; an address-space limit (``RLIMIT_AS``) stays
as a backstop against runaway native allocations, far above the cap (:func:`backstop`): a
``MemoryError`` (or native code dying) there is also ``"memory"``, its ``detail`` saying
"address-space reservation of X hit the backstop Y (resident Z, below the cap C)".

The child reports the stage it is in (:func:`set_stage`), so the verdict can say where it
stopped; what it prints goes to the same terminal or file (or, when the parent's ``sys.stdout``
/ ``sys.stderr`` are not its file descriptors 1 / 2, as under a test's capture, is forwarded),
or to a log file.

The start method is the caller's choice (``start_method``): ``"fork"`` (the default) copies the
parent, so ``fn`` may be any callable and starts in milliseconds, but it is safe only in a
process that runs no other threads (a lock another thread holds at the fork stays locked in
the child: the command line, a script); a forked child's resident set starts with the pages it
shares with its parent. ``"spawn"`` starts a fresh interpreter (about half a second of imports;
``fn`` and its arguments must pickle), safe whatever threads the parent runs
(:mod:`synthesis.pipeline` starts its background runs this way).
"""

from __future__ import annotations

import contextlib
import errno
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
    "LimitedJob",
    "backstop",
    "default_max_memory",
    "format_bytes",
    "parse_memory",
    "run_limited",
    "set_stage",
    "start_limited",
]

START_METHODS = ("fork", "spawn", "forkserver")

_CHILD: dict[str, Any] = {}  # in a limited child: the pipe to the parent and its lock
_CAP_EXIT = 86  # the exit status of a child its own thread stopped at the resident cap
_WATCH_S = 0.05  # how often the child's thread (and a waiting parent) read the resident set


@dataclass
class Limited:
    """The outcome of :func:`run_limited` (or of a :class:`LimitedJob`).

    ``status``: ``"ok"`` (``value`` is the result), ``"error"`` (``error`` was raised),
    ``"timeout"``, ``"memory"`` (the resident set reached the cap, or an allocation failed at
    the address-space backstop; ``detail`` says which, with the figures) or ``"died"`` (the
    child ended without an answer, or was killed by :meth:`LimitedJob.kill`; ``detail`` says
    how). ``stage``: the last :func:`set_stage`. ``peak_bytes``: the child's largest address
    space seen; ``peak_rss_bytes``: its peak resident set (the larger of ``getrusage``'s
    ``ru_maxrss`` and the resident sets read; after a fork it includes the pages shared with
    the parent).
    """

    status: str
    value: Any = None
    error: BaseException | None = None
    stage: str | None = None
    seconds: float = 0.0
    detail: str = ""
    peak_bytes: int = 0
    peak_rss_bytes: int = 0

    @property
    def peak_rss_mib(self) -> float:
        """The resident peak in MiB (for reports)."""
        return round(self.peak_rss_bytes / 2**20, 1)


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
    """``"8G"``, ``"500M"``, ``"1.5g"``, ``"4096"`` (bytes) -> bytes; ``ValueError`` otherwise:
    below 64M, or above what this machine could ever address (1024 x its memory, at most
    2**62 bytes)."""
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*([kmgtb]?)i?b?\s*", str(text).lower())
    if not m:
        raise ValueError(f"memory size {text!r}: expected a number with K, M, G or T (e.g. 8G)")
    value = float(m.group(1)) * _UNITS[m.group(2)]
    if math.isfinite(value) and value < 64 << 20:
        raise ValueError(f"memory size {text!r}: at least 64M")
    try:
        physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        physical = 0
    ceiling = min(2**62, 1024 * physical) if physical > 0 else 2**62
    if not value <= ceiling:
        raise ValueError(
            f"memory size {text!r} is more than this machine could ever address: at most "
            f"{format_bytes(ceiling)}" + (" (1024 x its memory)" if ceiling < 2**62 else "")
        )
    return int(value)


def format_bytes(n: float, digits: int = 3) -> str:
    """A byte count for messages, to ``digits`` significant digits: ``12.5 GiB``, ``300 MiB``."""
    for unit, size in (("TiB", 1 << 40), ("GiB", 1 << 30), ("MiB", 1 << 20)):
        if n >= size:
            return f"{n / size:.{digits}g} {unit}"
    return f"{int(n)} B"


def _on_fd(stream: Any, fd: int) -> bool:
    """Does ``stream`` write to file descriptor ``fd`` (the child can then write itself)?"""
    try:
        return stream.fileno() == fd
    except (AttributeError, OSError, ValueError):
        return False


def _redirect_to(log: str) -> None:
    """Child: file descriptors 1 and 2, ``sys.stdout`` and ``sys.stderr`` append to ``log``."""
    fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    for target in (1, 2):
        os.dup2(fd, target)
    os.close(fd)
    sys.stdout = open(1, "w", buffering=1, encoding="utf-8", closefd=False)  # noqa: SIM115
    sys.stderr = open(2, "w", buffering=1, encoding="utf-8", closefd=False)  # noqa: SIM115


def backstop(cap: int) -> int:
    """The address-space limit behind a resident cap of ``cap`` bytes: ``max(4 x cap, cap +
    8 GiB)``, at most 2**62 bytes and the hard ``RLIMIT_AS``."""
    want = min(max(4 * cap, cap + (8 << 30)), 2**62)
    _, hard = resource.getrlimit(resource.RLIMIT_AS)
    return want if hard == resource.RLIM_INFINITY else min(want, int(hard))


def _child(
    conn: Any,
    fn: Callable[..., Any],
    args: tuple,
    kwargs: dict,
    cap: int | None,
    forward: tuple[bool, bool],
    log: str | None,
) -> None:
    _CHILD["conn"], _CHILD["lock"] = conn, threading.Lock()
    if log is not None:
        _redirect_to(log)
    else:
        # streams that are the parent's own stdout / stderr stay (terminals keep their progress
        # bars); others (a test's capture buffer) are forwarded to the parent's
        if forward[0]:
            sys.stdout = _PipeWriter("out")  # type: ignore[assignment]
        if forward[1]:
            sys.stderr = _PipeWriter("err")  # type: ignore[assignment]
    if cap is not None:
        _, hard = resource.getrlimit(resource.RLIMIT_AS)
        with contextlib.suppress(ValueError, OSError):
            resource.setrlimit(resource.RLIMIT_AS, (backstop(cap), hard))
    threading.Thread(target=_watch, args=(cap,), daemon=True).start()
    try:
        value = fn(*args, **kwargs)
    except MemoryError as exc:
        _send("memory", _memory_detail(cap, exc))
        return
    except BaseException as exc:  # noqa: BLE001 - everything goes back to the parent
        # C code failing to allocate (SystemError, ENOMEM, ...) at the backstop
        if cap is not None and (_is_enomem(exc) or _near(_statm()[0], backstop(cap))):
            _send("memory", _memory_detail(cap, exc))
            return
        try:
            import pickle

            pickle.dumps(exc)
            _send("error", exc)
        except Exception:  # noqa: BLE001 - an exception that does not pickle
            _send("error", RuntimeError(f"{type(exc).__name__}: {exc}"))
        return
    finally:
        with contextlib.suppress(Exception):
            sys.stdout.flush()
            sys.stderr.flush()
    try:
        _send("size", _sizes())
        _send("ok", value)
    except MemoryError as exc:
        _send("memory", _memory_detail(cap, exc))


def _is_enomem(exc: BaseException) -> bool:
    return isinstance(exc, OSError) and exc.errno == errno.ENOMEM


def _statm(path: str = "/proc/self/statm") -> tuple[int, int]:
    """The address space and the resident set in bytes of the process whose ``statm`` is
    ``path`` (``(0, 0)`` where /proc is not available)."""
    # bytes, not text: a text read looks its codec up, and a process forked while another of
    # its parent's threads was importing that codec finds the import half done
    # ("LookupError: unknown encoding"), as a nested limited run on CI did
    try:
        fd = os.open(path, os.O_RDONLY)
        try:
            data = os.read(fd, 256)
        finally:
            os.close(fd)
        fields = data.split()
        page = os.sysconf("SC_PAGE_SIZE")
        return int(fields[0]) * page, int(fields[1]) * page
    except (OSError, ValueError, IndexError):
        return 0, 0


def _near(size: int, cap: int) -> bool:
    """Within 256 MiB (or 10 %) of ``cap``?"""
    return size > cap - max(256 << 20, cap // 10)


def _peak_rss() -> int:
    """This process's peak resident set in bytes (``ru_maxrss`` is in KiB on Linux)."""
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def _sizes() -> tuple[int, int, int]:
    """(address space, peak resident set, resident set) of this process, in bytes."""
    space, resident = _statm()
    return space, max(_peak_rss(), resident), resident


def _over_cap(resident: int, cap: int) -> str:
    # 4 digits: "1.003 GiB reached the cap 1 GiB", not "1 GiB reached the cap 1 GiB"
    return f"resident set {format_bytes(resident, 4)} reached the cap {format_bytes(cap, 4)}"


def _at_backstop(space: int, stop: int, resident: int, cap: int) -> str:
    return (
        f"address-space reservation of {format_bytes(space)} hit the backstop "
        f"{format_bytes(stop)} (resident {format_bytes(resident)}, below the cap "
        f"{format_bytes(cap)})"
    )


def _memory_detail(cap: int | None, exc: BaseException) -> str:
    """Child: why ``exc`` (an allocation that failed) is the memory verdict, with the figures."""
    space, resident = _statm()
    why = f"{type(exc).__name__}: {exc}"[:200].rstrip(": ")
    if cap is None:
        return f"{why} (address space {format_bytes(space)}, resident {format_bytes(resident)})"
    if resident > cap:
        return _over_cap(resident, cap)
    stop = backstop(cap)
    if _near(space, stop):
        return _at_backstop(space, stop, resident, cap)
    return (  # one request too large for the backstop, the reservation so far well below it
        f"an allocation beyond the address-space backstop {format_bytes(stop)} failed ({why}; "
        f"reserved {format_bytes(space)}, resident {format_bytes(resident)}, below the cap "
        f"{format_bytes(cap)})"
    )


def _stop_at_cap(sizes: tuple[int, int, int], cap: int) -> None:
    """Child: tell the parent that the resident set reached ``cap`` and end the process now
    (``os._exit``: the main thread may be inside native code that never sees an exception)."""
    lock = _CHILD.get("lock")
    # the main thread may hold the pipe's lock, blocked on a full pipe: exit anyway (the
    # parent knows the exit status)
    if lock is not None and lock.acquire(timeout=1.0):
        with contextlib.suppress(BrokenPipeError, OSError):
            _CHILD["conn"].send(("size", sizes))
            _CHILD["conn"].send(("memory", _over_cap(sizes[2], cap)))
    os._exit(_CAP_EXIT)


def _watch(
    cap: int | None, period: float = _WATCH_S, step: int = 4 << 20, every: float = 5.0
) -> None:
    """Child: stop the process when its resident set exceeds ``cap``; send the address space
    and the peak resident set to the parent (so that a child killed by native code out of
    memory is still recognised): when one grew by ``step`` bytes since the last report, else
    every ``every`` seconds (a parent that polls rarely does not find the pipe full of
    reports). Reads every ``period`` seconds."""
    last, t_last = (-step, -step), 0.0
    while True:
        now = _sizes()
        if cap is not None and now[2] > cap:
            _stop_at_cap(now, cap)
        t = time.monotonic()
        if any(n - o >= step for n, o in zip(now[:2], last, strict=True)) or t - t_last >= every:
            _send("size", now)
            last, t_last = now[:2], t
        time.sleep(period)


class LimitedJob:
    """A computation started by :func:`start_limited`, running in its child process.

    :meth:`poll` returns ``None`` while it runs and the :class:`Limited` outcome once it has
    ended; :meth:`wait` blocks until then; :meth:`kill` ends it now (status ``"died"``). The
    deadline is enforced by these calls: the owner calls ``poll`` regularly or ``wait`` (what the
    child prints to a forwarded stream waits in the pipe until then); they also read the
    child's resident set and stop it beyond the cap (the child's own thread does too, unless
    native code holds the GIL). Safe to share between threads (one may ``wait`` while another
    calls ``kill``).
    """

    def __init__(
        self,
        proc: Any,
        recv: Any,
        t0: float,
        timeout: float | None,
        max_memory: int | None,
    ) -> None:
        self._proc, self._recv, self._t0 = proc, recv, t0
        self._deadline = None if timeout is None else t0 + timeout
        self._max_memory = max_memory
        self._resident, self._t_read = 0, -math.inf  # the child's resident set, read when
        self._out = Limited("died")
        self._result: Limited | None = None
        self._lock = threading.Lock()

    @property
    def pid(self) -> int:
        """The child's process id."""
        return int(self._proc.pid)

    @property
    def stage(self) -> str | None:
        """The stage the child reported last (:func:`set_stage`)."""
        return self._out.stage

    def poll(self) -> Limited | None:
        """The outcome when the computation has ended (or its deadline passed), else ``None``."""
        with self._lock:
            while self._result is None:
                ended, drained = self._step(0.0)
                if ended:
                    self._finish()
                elif drained:
                    return None
            return self._result

    def wait(self) -> Limited:
        """Block until the computation ends (at the latest at its deadline); the outcome."""
        while True:
            with self._lock:  # one step at a time: kill() from another thread gets its turn
                if self._result is not None:
                    return self._finished()
                left = None if self._deadline is None else self._deadline - time.perf_counter()
                most = 2 * _WATCH_S  # also how often the resident set is read
                ended, _ = self._step(most if left is None else max(0.0, min(most, left)))
                if ended:
                    self._finish()

    def kill(self) -> Limited:
        """End the computation now (if it still runs: status ``"died"``, ``detail`` says it was
        killed); the outcome."""
        with self._lock:
            if self._result is None:
                self._out.detail = "killed by its owner"
                self._finish()
            return self._finished()

    def _finished(self) -> Limited:
        assert self._result is not None
        return self._result

    def _step(self, wait: float) -> tuple[bool, bool]:
        """Handle one message (waiting up to ``wait`` s for it): ``(ended, nothing to read)``."""
        if self._deadline is not None and time.perf_counter() >= self._deadline:
            # what the child sent already still counts (a bounded number of messages: a
            # chatty child does not postpone its deadline); then the time is up
            for _ in range(1000):
                if not self._recv.poll(0):
                    break
                if self._handle():
                    return True, False
            self._out.status = "timeout"
            return True, True
        if self._read_resident():
            return True, True
        if self._recv.poll(wait):
            return self._handle(), False
        if not self._proc.is_alive() and not self._recv.poll(0):
            return True, True
        return False, True

    def _read_resident(self) -> bool:
        """Read the child's resident set (at most every ``_WATCH_S`` s); beyond the cap, kill
        the child: ``True`` when that (or what it had sent already) ends the computation."""
        cap, t = self._max_memory, time.monotonic()
        if cap is None or t - self._t_read < _WATCH_S:
            return False
        self._t_read = t
        space, resident = _statm(f"/proc/{self._proc.pid}/statm")  # zeros once it has ended
        out = self._out
        out.peak_bytes = max(out.peak_bytes, space)
        out.peak_rss_bytes = max(out.peak_rss_bytes, resident)
        self._resident = resident or self._resident
        if resident <= cap:
            return False
        self._proc.kill()
        for _ in range(1000):  # an answer it had sent already counts
            if not self._recv.poll(0):
                break
            if self._handle():
                return True
        out.status, out.detail = "memory", _over_cap(resident, cap)
        return True

    def _handle(self) -> bool:
        """Read and handle one message; ``True`` when it ends the computation."""
        out = self._out
        try:
            kind, payload = self._recv.recv()
        except (EOFError, OSError):
            return True
        if kind == "stage":
            out.stage = payload
        elif kind == "size":
            out.peak_bytes = max(out.peak_bytes, int(payload[0]))
            out.peak_rss_bytes = max(out.peak_rss_bytes, int(payload[1]))
            self._resident = int(payload[2])
        elif kind in ("out", "err"):
            (sys.stdout if kind == "out" else sys.stderr).write(payload)
        elif kind == "ok":
            out.status, out.value = "ok", payload
            return True
        elif kind == "error":
            out.status, out.error = "error", payload
            return True
        elif kind == "memory":
            out.status = "memory"
            out.detail = str(payload or "out of memory")
            return True
        return False

    def _finish(self) -> None:
        out, proc = self._out, self._proc
        try:
            if out.status in ("ok", "error", "memory"):
                proc.join(5.0)
            if proc.is_alive():
                proc.kill()
            proc.join()
        finally:
            self._recv.close()
        out.seconds = time.perf_counter() - self._t0
        cap = self._max_memory
        if out.status == "died" and not out.detail:
            code = proc.exitcode
            out.detail = f"exit code {code}" if code is None or code >= 0 else f"signal {-code}"
            if cap is not None and code == _CAP_EXIT:  # its thread stopped it at the cap
                out.status = "memory"
                out.detail = f"resident set above the cap {format_bytes(cap)} ({out.detail})"
            elif cap is not None and _near(out.peak_bytes, stop := backstop(cap)):
                out.status = "memory"  # native code ran out of address space and exited
                why = out.detail
                out.detail = _at_backstop(out.peak_bytes, stop, self._resident, cap)
                out.detail += f", {why}"
            elif cap is not None and code is not None and code < 0:
                out.detail += " (possibly the memory limit)"
        self._result = out


def start_limited(
    fn: Callable[..., Any],
    *args: Any,
    timeout: float | None = None,
    max_memory: int | None = None,
    start_method: str = "fork",
    log: str | os.PathLike[str] | None = None,
    **kwargs: Any,
) -> LimitedJob:
    """Start ``fn(*args, **kwargs)`` in a child process, killed ``timeout`` seconds from now,
    with its resident set capped at ``max_memory`` bytes; returns at once. ``fn``'s result
    must pickle. ``start_method``: see the module docstring (``"spawn"`` also needs ``fn``,
    its arguments and what it raises to pickle). ``log``: the child's output (file descriptors
    1 and 2) is appended to this file instead of going to the parent's streams. A daemonic
    process (a ``multiprocessing.Pool`` worker) cannot start the child; a worker of
    ``concurrent.futures.ProcessPoolExecutor`` can."""
    if start_method not in START_METHODS:
        raise ValueError(f"start_method {start_method!r}: one of {', '.join(START_METHODS)}")
    ctx = mp.get_context(start_method)
    recv, send = ctx.Pipe(duplex=False)
    forward = (not _on_fd(sys.stdout, 1), not _on_fd(sys.stderr, 2))
    t0 = time.perf_counter()
    proc = ctx.Process(
        target=_child,
        args=(send, fn, args, kwargs, max_memory, forward, None if log is None else str(log)),
    )
    proc.start()
    send.close()
    return LimitedJob(proc, recv, t0, timeout, max_memory)


def run_limited(
    fn: Callable[..., Any],
    *args: Any,
    timeout: float | None = None,
    max_memory: int | None = None,
    start_method: str = "fork",
    **kwargs: Any,
) -> Limited:
    """Run ``fn(*args, **kwargs)`` in a child process (forked unless ``start_method`` says
    otherwise), killed after ``timeout`` seconds, with its resident set capped at
    ``max_memory`` bytes; ``fn``'s result must pickle. Blocks; :func:`start_limited` is the
    non-blocking form."""
    job = start_limited(
        fn, *args, timeout=timeout, max_memory=max_memory, start_method=start_method, **kwargs
    )
    return job.wait()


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
