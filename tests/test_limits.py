"""Limits that hold for the whole command, and bad input that never becomes a verdict (issue 11):
``--timeout`` and ``--max-memory`` of ``abocd synthesize`` / ``verify``, the ltlsynt knowledge
engine's timeout, too-fine grids refused up front, one-line errors for edited controller files,
non-finite parameters and directories."""

from __future__ import annotations

import json
import mmap
import os
import re
import time

import numpy as np
import pytest

from abocd.cli import main
from synthesis.engines.ltlsynt.knowledge import ltlsynt_knowledge
from synthesis.limits import backstop, parse_memory, run_limited, start_limited

ENV = "ABoCD-PointTiles-v0"
# three request-grant pairs whose parity automaton Spot needs many seconds to determinize
HARD_K = 3
HARD = (
    " & ".join(f"(G F r{i} -> G F g{i})" for i in range(HARD_K))
    + " & G F ("
    + " | ".join(f"r{i} & X g{i}" for i in range(HARD_K))
    + ")"
)
HARD_INS = [f"r{i}" for i in range(HARD_K)]
HARD_OUTS = [f"g{i}" for i in range(HARD_K)]


def _allocate(n: int) -> int:
    return int(np.ones(n, dtype=np.uint8).sum())


def test_run_limited_reports_results_errors_timeouts_and_memory() -> None:
    assert run_limited(_allocate, 1000).value == 1000
    err = run_limited(parse_memory, "lots")
    assert err.status == "error" and isinstance(err.error, ValueError)
    slow = run_limited(time.sleep, 30, timeout=0.5)
    assert slow.status == "timeout" and slow.seconds < 5
    big = run_limited(_allocate, 64 << 30, max_memory=2 << 30)
    assert big.status == "memory"
    assert parse_memory("1.5G") == 3 << 29 and parse_memory("500m") == 500 << 20
    with pytest.raises(ValueError, match="64M"):
        parse_memory("1k")


def test_a_limited_job_is_polled_waited_for_and_killed() -> None:
    job = start_limited(time.sleep, 30, timeout=20)
    assert job.poll() is None and job.pid > 0
    killed = job.kill()
    assert killed.status == "died" and "killed" in killed.detail and killed.seconds < 5
    assert job.poll() is killed and job.wait() is killed  # the outcome stays
    done = start_limited(_allocate, 1 << 20)
    while (lim := done.poll()) is None:
        time.sleep(0.01)
    assert lim.status == "ok" and lim.value == 1 << 20 and lim.peak_rss_bytes > 0
    timeout = start_limited(time.sleep, 30, timeout=0.3).wait()
    assert timeout.status == "timeout" and timeout.seconds < 5


def test_a_spawned_child_gives_the_same_verdicts() -> None:
    assert run_limited(_allocate, 1000, start_method="spawn").value == 1000
    err = run_limited(parse_memory, "lots", start_method="spawn")
    assert err.status == "error" and isinstance(err.error, ValueError)
    big = run_limited(_allocate, 64 << 30, max_memory=2 << 30, start_method="spawn")
    assert big.status == "memory"
    with pytest.raises(ValueError, match="start_method"):
        start_limited(_allocate, 1, start_method="thread")


def _resident() -> int:
    """This process's resident set in bytes (a forked child starts at most at it)."""
    with open("/proc/self/statm", encoding="ascii") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def _touch(total: int, then_hold_the_gil: bool = False) -> int:
    """Allocate and write ``total`` bytes in 16 MiB pieces (resident, unlike a reservation)."""
    keep = [np.ones(16 << 20, dtype=np.uint8) for _ in range(total >> 24)]
    if then_hold_the_gil:  # C code that never lets the child's own thread run
        sum(range(10**12))
    return len(keep)


def _reserve(size: int) -> int:
    """Reserve ``size`` bytes of address space twice (an anonymous map, a numpy array) without
    touching them, as numpy, numba and Spot do."""
    m = mmap.mmap(-1, size)
    a = np.empty(size, dtype=np.uint8)
    time.sleep(0.3)  # the resident set is read meanwhile
    return len(m) + a.size


def _reserve_without_end() -> None:
    keep = []
    while True:
        keep.append(mmap.mmap(-1, 256 << 20))


RESIDENT_AT_CAP = r"resident set [0-9.]+ [MG]iB reached the cap [0-9.]+ [MG]iB"


def test_the_memory_cap_is_on_the_resident_set() -> None:
    """1 GiB touched under a cap 150 MiB above this process: stopped at the cap, by resident
    set; 2 x 2 GiB only reserved under a 300 MiB-higher cap: not stopped (the old address-space
    cap refused it)."""
    cap = _resident() + (150 << 20)
    t0 = time.perf_counter()
    touched = run_limited(_touch, 1 << 30, max_memory=cap, timeout=60)
    assert touched.status == "memory" and re.fullmatch(RESIDENT_AT_CAP, touched.detail), touched
    assert cap <= touched.peak_rss_bytes < cap + (400 << 20) and time.perf_counter() - t0 < 20
    reserved = run_limited(_reserve, 2 << 30, max_memory=_resident() + (300 << 20), timeout=60)
    assert reserved.status == "ok" and reserved.value == 4 << 30, reserved
    assert reserved.peak_bytes > 4 << 30 and reserved.peak_rss_bytes < _resident() + (300 << 20)
    spawned = run_limited(_touch, 1 << 30, max_memory=cap, timeout=60, start_method="spawn")
    assert spawned.status == "memory" and re.fullmatch(RESIDENT_AT_CAP, spawned.detail)


def test_the_parent_enforces_the_cap_when_the_child_holds_the_gil() -> None:
    cap = _resident() + (150 << 20)
    lim = run_limited(_touch, 600 << 20, True, max_memory=cap, timeout=60)
    assert lim.status == "memory" and re.fullmatch(RESIDENT_AT_CAP, lim.detail), lim
    assert lim.seconds < 20


def test_an_address_space_runaway_hits_the_backstop_and_says_so() -> None:
    cap = _resident() + (300 << 20)
    stop = backstop(cap)
    assert stop == cap + (8 << 30)
    lim = run_limited(_reserve_without_end, max_memory=cap, timeout=60)
    assert lim.status == "memory", lim
    assert re.fullmatch(
        # units follow the sizes: the test process alone is about 1 GiB in the full suite
        r"address-space reservation of [0-9.]+ GiB hit the backstop [0-9.]+ GiB "
        r"\(resident [0-9.]+ [KMG]iB, below the cap [0-9.]+ [KMG]iB\)",
        lim.detail,
    ), lim.detail
    assert lim.peak_rss_bytes < cap


def _nested() -> bool | None:
    return ltlsynt_knowledge("G (r -> F g)", ["r"], ["g"], timeout=30).realizable


def test_limited_runs_nest() -> None:
    assert run_limited(_nested, timeout=60).value is True


def test_ltlsynt_knowledge_engine_keeps_its_timeout(capsys) -> None:
    t0 = time.perf_counter()
    res = ltlsynt_knowledge(HARD, HARD_INS, HARD_OUTS, timeout=1.0)
    assert res.realizable is None and res.report["stopped"] == "timeout"
    assert time.perf_counter() - t0 < 6
    t0 = time.perf_counter()
    argv = [
        "ltlsynt",
        "--formula",
        HARD,
        "--ins",
        ",".join(HARD_INS),
        "--outs",
        ",".join(HARD_OUTS),
        "--engine",
        "knowledge",
        "--timeout",
        "1",
    ]
    assert main(argv) == 2  # UNKNOWN: not a verdict (Spot: 0, 1 verdicts, 2 otherwise)
    assert time.perf_counter() - t0 < 6
    assert "UNKNOWN" in capsys.readouterr().out.upper()


def test_synthesize_timeout_holds_for_the_whole_command(tmp_path, capsys) -> None:
    """The SAT engine on ABoCD-Tiles-v0 runs for minutes; --timeout 3 ends the command."""
    out, rep = tmp_path / "c.json", tmp_path / "r.json"
    t0 = time.perf_counter()
    code = main(
        [
            "synthesize",
            "ABoCD-Tiles-v0",
            "--engine",
            "sat",
            "--timeout",
            "3",
            "--quiet",
            "--out",
            str(out),
            "--report",
            str(rep),
        ]
    )
    assert code == 1 and time.perf_counter() - t0 < 8
    report = json.loads(rep.read_text())
    assert report["stopped"] == "timeout" and report["realizable"] is None
    assert not out.exists()
    assert "unknown: timeout after 3 s" in capsys.readouterr().err


def test_memory_limit_is_a_verdict_with_its_own_exit_code(tmp_path, capsys) -> None:
    """The SAT engine on ABoCD-Tiles-v0 needs gigabytes; 150 MiB more than this process holds
    already ends it with the memory verdict (a forked child starts with the parent's pages)."""
    out, rep = tmp_path / "c.json", tmp_path / "r.json"
    cap_mib = (_resident() >> 20) + 150
    cap = f"{cap_mib}M"
    code = main(
        [
            "synthesize",
            "ABoCD-Tiles-v0",
            "--engine",
            "sat",
            "--quiet",
            "--timeout",
            "120",
            "--max-memory",
            cap,
            "--out",
            str(out),
            "--report",
            str(rep),
        ]
    )
    assert code == 3 and not out.exists()
    err = capsys.readouterr().err
    assert re.search(r"unknown: memory limit: " + RESIDENT_AT_CAP + r" \(in \w+", err), err
    report = json.loads(rep.read_text())
    assert report["stopped"] == "memory" and re.fullmatch(RESIDENT_AT_CAP, report["detail"])
    assert report["peak_rss_mib"] >= cap_mib


@pytest.mark.parametrize(
    ("env_id", "extra"),
    [
        ("ABoCD-Tiles-v0", ["--eta", "1e-9", "1e-9", "1.5707963267948966"]),
        ("ABoCD-NoisyPosition-v0", ["--env-kwargs", '{"measurement_eta": 1e-6}']),
    ],
)
def test_a_grid_too_fine_for_memory_is_refused_up_front(env_id, extra, tmp_path, capsys) -> None:
    t0 = time.perf_counter()
    code = main(["synthesize", env_id, *extra, "--quiet", "--out", str(tmp_path / "c.json")])
    err = capsys.readouterr().err
    assert code == 3 and "would need about" in err and "GiB" in err, err
    assert time.perf_counter() - t0 < 10


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--eta", "inf", "0.5"], "positive finite"),
        (["--eta", "nan", "0.5"], "positive finite"),
        (["--env-kwargs", '{"speed": NaN}'], "speed must be a finite number"),
        (["--env-kwargs", '{"disturbance": [0.01, Infinity]}'], "disturbance must be finite"),
        (["--env-kwargs", '{"tau": Infinity}'], "tau must be a finite number"),
        (["--env-kwargs", '{"substeps": 1}'], "substeps"),
    ],
)
def test_non_finite_parameters_are_bad_input(argv, needle, tmp_path, capsys) -> None:
    code = main(["synthesize", ENV, *argv, "--quiet", "--out", str(tmp_path / "c.json")])
    err = capsys.readouterr().err
    assert code == 2 and needle in err, err
    assert len(err.strip().splitlines()) == 1


def test_directories_are_refused_before_any_work(tmp_path, capsys) -> None:
    t0 = time.perf_counter()
    assert main(["synthesize", ENV, "--quiet", "--out", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err
    assert (
        main(
            [
                "synthesize",
                ENV,
                "--quiet",
                "--layout",
                str(tmp_path),
                "--out",
                str(tmp_path / "c.json"),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "is a directory" in err and "does not exist" not in err
    assert time.perf_counter() - t0 < 10


@pytest.fixture(scope="module")
def controller(tmp_path_factory):
    path = tmp_path_factory.mktemp("lim") / "c.json"
    assert main(["synthesize", ENV, "--quiet", "--out", str(path)]) == 0
    return path


@pytest.mark.parametrize(
    ("field", "value", "needle"),
    [
        ("env_id", "ABoCD-Tiles-v0", "the controller file's eta"),
        ("abstraction_options", {"observation_boundary": "fuzzy"}, "abstraction_options"),
        ("abstraction_options", {"speed": 2}, "abstraction_options key 'speed'"),
        ("abstraction_options", "closed", "must be an object"),
        ("eta", "fine", "problem.eta"),
        ("eta", [0.5, -1], "problem.eta"),
        ("layout", 3, "problem.layout"),
    ],
)
def test_edited_controller_files_give_one_line_errors(
    controller, field, value, needle, tmp_path, capsys
) -> None:
    from synthesis.controller.file_format import document_checksum

    doc = json.loads(controller.read_text())
    doc["problem"][field] = value
    doc["checksum"] = document_checksum(doc)
    edited = tmp_path / "edited.json"
    edited.write_text(json.dumps(doc))
    code = main(["verify", str(edited), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and needle in err, err
    assert "--eta" not in err and len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_verify_refuses_an_integrator_parameter(controller, capsys) -> None:
    assert main(["verify", str(controller), "--quiet", "--env-kwargs", '{"substeps": 1}']) == 2
    assert "substeps" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("field", "value"),
    [("tau", float("nan")), ("disturbance", (0.01, float("inf"))), ("eta", (0.5, float("nan")))],
)
def test_a_control_problem_with_non_finite_numbers_is_refused(field, value) -> None:
    import dataclasses

    import gymnasium as gym

    import abocd_gym  # noqa: F401
    from synthesis.abstraction.errors import ProblemAbstractionError
    from synthesis.abstraction.problem_abstraction import abstract_problem

    problem = gym.make(ENV).unwrapped.control_problem
    with pytest.raises(ProblemAbstractionError, match=f"{field} must be finite"):
        abstract_problem(dataclasses.replace(problem, **{field: value}))
