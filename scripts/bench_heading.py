"""The disturbed continuous-heading unicycle (issue 13, item 4): how far does synthesis get?

    python scripts/bench_heading.py                     # the default tries, 120 s / 4G each
    python scripts/bench_heading.py --timeout 60 --only lattice,pi8-d0.01-compass4

Each try is the robot of ``ABoCD-Tiles-v0`` (quarter-turn arcs, ``turn_rate = pi/2``) on a
layout, with the heading *not* on a lattice: ``th_dot = omega + w3``, ``|w3| <= d3``, and a
heading grid of ``eta_theta``; the sensor is the tile colour, or the colour and a coarse compass
(:class:`abocd_gym.sensors.CompassSensor`, observation ``(colour, sector)``, product map from
:func:`abocd_gym.compass.with_compass`). Per try, in a subprocess of its own (so that the peak
memory, from ``wait4``, is that try's): cells, transitions, observations, ambiguous cells, the
full-observation winning pairs (cells whose initial pair wins when the cell is seen: the upper
bound of what output feedback can do), and the knowledge engine's verdict under
``synthesis.limits.run_limited`` (time and memory limit), with the certificate when it answers.
Writes ``docs/img/heading_bench.json``; one line per try on stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from synthesis.limits import wait_with_deadline

ROOT = Path(__file__).resolve().parents[1]
PI = math.pi

#: name -> (layout, eta_theta, heading disturbance d3, compass sectors or 0, compass offset
#: [, turn_rate: default the layout's pi/2])
TRIES: dict[str, tuple] = {
    "lattice": ("tiles4x4", PI / 2, 0.0, 0, 0.0),  # ABoCD-Tiles-v0 itself (the reference)
    "pi8-d0.01": ("tiles4x4", PI / 8, 0.01, 0, 0.0),
    "pi8-d0.01-compass4": ("tiles4x4", PI / 8, 0.01, 4, -3 * PI / 16),
    "pi8-d0.01-compass8": ("tiles4x4", PI / 8, 0.01, 8, -PI / 16),
    "pi8-d0.05-compass8": ("tiles4x4", PI / 8, 0.05, 8, -PI / 16),
    "pi16-d0.01": ("tiles4x4", PI / 16, 0.01, 0, 0.0),
    "pi16-d0.01-compass8": ("tiles4x4", PI / 16, 0.01, 8, -PI / 32),
    "pi16-d0.01-compass16": ("tiles4x4", PI / 16, 0.01, 16, -PI / 32),
    "pi16-d0.01-compass32": ("tiles4x4", PI / 16, 0.01, 32, -PI / 32),  # the heading cell itself
    "p3-pi16-d0.01": ("paper3x3_ongrid", PI / 16, 0.01, 0, 0.0),
    "p3-pi16-d0.01-compass16": ("paper3x3_ongrid", PI / 16, 0.01, 16, -PI / 32),
    "p3-pi16-d0.01-compass32": ("paper3x3_ongrid", PI / 16, 0.01, 32, -PI / 32),
    # a 3 m x 3 m mosaic (one tile per cell, as tiles4x4): localising, and half the cells
    "m3-lattice": ("mosaic3x3", PI / 2, 0.0, 0, 0.0),
    "m3-pi16-d0.01-compass32": ("mosaic3x3", PI / 16, 0.01, 32, -PI / 32),
    "m3-pi32-d0.01": ("mosaic3x3", PI / 32, 0.01, 0, 0.0),
    "m3-pi32-d0.01-compass64": ("mosaic3x3", PI / 32, 0.01, 64, -PI / 64),
    # finer turns (arcs of pi/4 and pi/8 per step instead of quarter turns): the controller can
    # steer against the abstract heading drift of one cell per step
    "m3-pi16-d0.01-turn4-compass32": ("mosaic3x3", PI / 16, 0.01, 32, -PI / 32, PI / 4),
    "m3-pi16-d0.01-turn8-compass32": ("mosaic3x3", PI / 16, 0.01, 32, -PI / 32, PI / 8),
    # inputs that correct the heading by 1 (and 2) heading cells per step, forward and in
    # place, next to the quarter turns (issue 24, item 4): the first route
    "m3-pi16-d0.01-compass32-corr1": ("mosaic3x3", PI / 16, 0.01, 32, -PI / 32, PI / 2, (1,)),
    "m3-pi16-d0.01-compass32-corr12": ("mosaic3x3", PI / 16, 0.01, 32, -PI / 32, PI / 2, (1, 2)),
    "m3-pi16-d0-compass32-corr1": ("mosaic3x3", PI / 16, 0.0, 32, -PI / 32, PI / 2, (1,)),
    # the reference heading on the lattice at pi/16, undisturbed: what re-gridding costs
    "m3-lattice-pi16": ("mosaic3x3", PI / 16, 0.0, 0, 0.0, PI / 2, (), True),
    # the disturbed heading held by an inner compass loop (ABoCD-HeadingHold-v0): the
    # heading-sensor route, with the compass inside the robot
    "held": (
        "tiles4x4",
        PI / 2,
        0.05,
        0,
        0.0,
        PI / 2,
        (),
        True,
        {"gain": 2.0, "compass_error": 0.035},
    ),
}


def mosaic3x3() -> str:
    """TOML of a 3 m x 3 m floor of 12.5 cm tiles (tiles4x4 cut down, edges on the grid)."""
    from abocd_gym.layout import dumps, load

    text = dumps(load("tiles4x4"))
    n = 24
    rows = ", ".join(
        '"' + "".join(".RGBY"[(i + 2 * j) % 5] for i in range(n)) + '"' for j in reversed(range(n))
    )
    head, _, rest = text.partition("[tiles]")
    _, _, tail = rest.partition("[[region]]")
    tail = tail.partition("[start]")[2]
    out = head.replace('name = "tiles4x4"', 'name = "mosaic3x3"')
    out = out.replace("hi = [4.0625, 4.0625]", "hi = [3.0625, 3.0625]", 1)
    out += (
        "[tiles]\norigin = [0.0625, 0.0625]\nsize = [0.125, 0.125]\n"
        'legend = { "." = "plain", R = "red", G = "green", B = "blue", Y = "yellow" }\n'
        f"rows = [{rows}]\n\n"
    )
    for name, prop, lo, hi in (("pillar", "obstacle", 1.1875, 1.9375),):
        out += (
            f'[[region]]\nname = "{name}"\nproposition = "{prop}"\n'
            f"lo = [{lo}, {lo}]\nhi = [{hi}, {hi}]\n\n"
        )
    out += (
        '[[region]]\nname = "pickup"\nproposition = "pickup"\n'
        "lo = [0.1875, 1.8125]\nhi = [0.9375, 2.5625]\n\n"
        '[[region]]\nname = "dropoff"\nproposition = "dropoff"\n'
        "lo = [2.1875, 0.5625]\nhi = [2.9375, 1.3125]\n\n[start]" + tail
    )
    return out


def _full_observation_wins(system: Any, formula: str) -> int:
    """Cells whose initial (cell, automaton state) pair wins when the cell is observed."""
    import numpy as np

    from synthesis.engines.knowledge.product import KnowledgeProduct
    from synthesis.engines.knowledge.tables import dba_tables

    pr = KnowledgeProduct(system, dba_tables(formula, system.propositions))
    w = pr.win_pair.reshape(system.n_states, -1)[:, pr.dba.initial[0]]
    return int(np.asarray(w).sum())


def _solve_and_certify(system: Any, formula: str, timeout: float) -> dict[str, Any]:
    from synthesis.certificate import certify
    from synthesis.engines.registry import synthesize
    from synthesis.limits import set_stage

    set_stage("synthesis")
    res = synthesize(system, formula, engine="knowledge", timeout=timeout)
    out = {k: v for k, v in res.report.items() if isinstance(v, int | float | str | bool)}
    out["realizable"] = res.realizable
    if res.mealy is not None:
        set_stage("certificate")
        out["certified"] = bool(certify(system, res.mealy, formula).ok)
    return out


def one(name: str, timeout: float, max_memory: int) -> dict[str, Any]:
    """The try ``name`` in this process (the engine in a limited child)."""
    import gymnasium as gym
    import numpy as np

    import abocd_gym  # noqa: F401
    from abocd_gym.compass import with_compass
    from abocd_gym.layout import loads
    from abocd_gym.sensors import CompassSensor
    from synthesis.abstraction.problem_abstraction import abstract_problem, problem_grid
    from synthesis.limits import run_limited

    layout, eta_t, d3, sectors, offset, *more = TRIES[name]
    # optional: turn rate, heading corrections (cells per step), heading lattice, heading hold
    turn, corrections, lattice, hold = list(more) + [PI / 2, (), False, None][len(more) :]
    kw: dict[str, Any] = {"layout": loads(mosaic3x3()) if layout == "mosaic3x3" else layout}
    if eta_t != PI / 2 or d3:
        kw.update(heading_lattice=lattice, eta=[0.125, 0.125, eta_t], disturbance=[0.01, 0.01, d3])
    if hold:
        kw["heading_hold"] = hold
    kw["turn_rate"] = turn
    problem = gym.make("ABoCD-Tiles-v0", **kw).unwrapped.control_problem
    if corrections:  # forward and in place, turning k heading cells per step
        v, extra = problem.inputs[0][0], []
        for k in corrections:
            for sign in (1, -1):
                rate = sign * k * eta_t / problem.tau
                extra += [
                    ((v, rate), f"forward_nudge{sign * k:+d}"),
                    ((0.0, rate), f"nudge{sign * k:+d}"),
                ]
        problem = replace(
            problem,
            inputs=problem.inputs + tuple(u for u, _ in extra),
            input_names=problem.input_names + tuple(n for _, n in extra),
        )
    t0 = time.perf_counter()
    system = abstract_problem(problem)
    if sectors:
        system = with_compass(system, problem_grid(problem), CompassSensor(sectors, offset))
    sizes = np.diff(system.succ_ptr)
    row: dict[str, Any] = {
        "try": name,
        "layout": layout,
        "eta_theta": round(eta_t, 6),
        "heading_disturbance": d3,
        "compass_sectors": sectors,
        "turn_rate": round(problem.inputs[1][1], 6),
        "corrections": list(corrections),
        "heading_hold": hold,
        "inputs": len(problem.inputs),
        "cells": int(system.n_states),
        "transitions": int(system.n_transitions),
        "successors_mean": round(float(sizes[sizes > 0].mean()), 2),
        "observations": int(system.n_observations),
        "observation_ambiguous": int((system.observations.sum(axis=1) > 1).sum()),
        "abstraction_seconds": round(time.perf_counter() - t0, 2),
    }
    t1 = time.perf_counter()
    lim = run_limited(
        _full_observation_wins, system, problem.formula, timeout=timeout, max_memory=max_memory
    )
    row["full_observation_winning_pairs"] = lim.value if lim.status == "ok" else lim.status
    row["full_observation_seconds"] = round(time.perf_counter() - t1, 2)
    lim = run_limited(
        _solve_and_certify,
        system,
        problem.formula,
        timeout,
        timeout=timeout + 5,
        max_memory=max_memory,
    )
    if lim.status == "ok":
        rep = lim.value
        row["verdict"] = (
            ("certified" if rep.get("certified") else "certificate failed")
            if rep["realizable"]
            else (
                "unrealizable" if rep["realizable"] is False else f"undecided: {rep.get('stopped')}"
            )
        )
        for k in ("positions", "knowledge_sets", "max_knowledge", "controller_states", "seconds"):
            row[k] = rep.get(k)
    elif lim.status == "error":
        row["verdict"] = f"error: {type(lim.error).__name__}: {lim.error}"
    else:
        row["verdict"] = f"undecided: {lim.status} (in {lim.stage})"
        row["seconds"] = round(lim.seconds, 1)
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--only", default=None, help=f"comma-separated tries of {', '.join(TRIES)}")
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--max-memory", default="4G")
    ap.add_argument("--out", default=str(ROOT / "docs" / "img" / "heading_bench.json"))
    ap.add_argument("--one", default=None, help=argparse.SUPPRESS)  # internal: one try
    args = ap.parse_args(argv)
    from synthesis.limits import parse_memory

    cap = parse_memory(args.max_memory)
    if args.one:
        print(json.dumps(one(args.one, args.timeout, cap)), flush=True)
        return 0
    names = args.only.split(",") if args.only else list(TRIES)
    bad = [n for n in names if n not in TRIES]
    if bad:
        ap.error(f"unknown try {', '.join(bad)}; known: {', '.join(TRIES)}")
    rows = []
    for k, name in enumerate(names, 1):
        print(f"[{k}/{len(names)}] {name} ...", file=sys.stderr, flush=True)
        cmd = [
            sys.executable,
            __file__,
            "--one",
            name,
            "--timeout",
            f"{args.timeout:g}",
            "--max-memory",
            args.max_memory,
        ]
        t0 = time.perf_counter()
        with tempfile.TemporaryFile("w+") as fo, tempfile.TemporaryFile("w+") as fe:
            proc = subprocess.Popen(cmd, stdout=fo, stderr=fe, text=True)
            deadline = t0 + 3 * args.timeout + 300  # a hung try: abstraction, two limited runs
            _, usage, _ = wait_with_deadline(proc, deadline)
            fo.seek(0)
            fe.seek(0)
            out, err = fo.read(), fe.read()
        lines = [ln for ln in out.splitlines() if ln.startswith("{")]
        row = (
            json.loads(lines[-1])
            if lines
            else {"try": name, "verdict": "error", "stderr": err[-800:]}
        )
        row["wall_seconds"] = round(time.perf_counter() - t0, 1)
        # ru_maxrss of the waited-for try: the largest peak RSS in its process tree (KiB)
        row["peak_mib"] = round(usage.ru_maxrss / 1024, 1)
        rows.append(row)
        print(f"[{k}/{len(names)}] {json.dumps(row)}", file=sys.stderr, flush=True)
    doc = {
        "command": " ".join(["scripts/bench_heading.py", *(argv or sys.argv[1:])]),
        "limits": {"timeout_s": args.timeout, "max_memory": args.max_memory},
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "rows": rows,
    }
    path = Path(args.out)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1))
    tmp.replace(path)
    print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
