"""Benchmark the grid abstraction against SCOTS v0.2 and on the ABoCD environments.

    python scripts/bench_abstraction.py --example scots-vehicle [--json FILE]
    python scripts/bench_abstraction.py --example tiles|noisy|point-tiles|point-noisy|all

Every measurement runs in a fresh subprocess so that its peak RSS (``ru_maxrss``) is its own.
CPU time is ``time.process_time`` around the abstraction call. The vehicle example is run on the
general path (every (cell, input) pair integrated) with two right-hand sides, the compiled one
(``synthesis/examples/_scots_vehicle.c`` around numpy's ``tan``) and the pure numpy one, and on the
translation-invariance path; the results are compared array by array (their digests).
``--plain-rhs`` adds SCOTS's own cos/sin formula in numpy.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

# ../shared/anchors/scots_vehicle.md
SCOTS = {
    "cells": 91035,
    "inputs": 49,
    "pairs": 4460715,
    "avoided_cells": 25690,
    "integrations": 3201905,
    "transitions": 35772302,
    "post_sizes": {8: 1497934, 12: 754636, 18: 211212, 27: 404866},
    "cpu_seconds": 2.12,
    "peak_rss_mib": 260.0,
}

ENV_IDS = {
    "tiles": "ABoCD-Tiles-v0",
    "noisy": "ABoCD-NoisyPosition-v0",
    "point-tiles": "ABoCD-PointTiles-v0",
    "point-noisy": "ABoCD-PointNoisyPosition-v0",
}
EXAMPLES = ["scots-vehicle", *ENV_IDS, "example-point"]


def _peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _digest(*arrays: object) -> str:
    # imported here, not at the top: OpenSSL's pages would count in the measured peak RSS
    import hashlib

    import numpy as np

    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def worker_vehicle(path: str, rhs: str) -> dict:
    import numpy as np

    from synthesis.abstraction import integrate
    from synthesis.abstraction.relation import abstract
    from synthesis.examples import scots_vehicle

    ex = scots_vehicle.vehicle_example(rhs=rhs)
    rss0 = _peak_rss_mib()
    t_cpu = time.process_time()
    t_wall = time.perf_counter()
    a = abstract(
        ex["state_grid"],
        ex["input_grid"],
        ex["post"],
        ex["radius_post"],
        avoid=ex["avoid"],
        translation=("auto" if path == "translation" else None),
    )
    cpu = time.process_time() - t_cpu
    wall = time.perf_counter() - t_wall
    rss = _peak_rss_mib()
    en = a.code != 0
    return {
        "example": "scots-vehicle",
        "path": path,
        "rhs": rhs,
        "cells": a.n_cells,
        "inputs": a.n_inputs,
        "pairs": a.n_pairs,
        "avoided_cells": a.meta["avoided_cells"],
        "integrations": a.meta["integrations"],
        "translation_dims": list(a.meta["translation_dims"]),
        "transitions": a.n_transitions,
        "post_sizes": {str(k): v for k, v in a.post_size_histogram().items()},
        "enabled_pairs": int(en.sum()),
        "cpu_seconds": round(cpu, 4),
        "wall_seconds": round(wall, 4),
        "peak_rss_mib": round(rss, 1),
        "rss_before_mib": round(rss0, 1),
        "relation_mib": round(a.nbytes / 2**20, 2),
        "bytes_per_transition": round(a.nbytes / max(1, a.n_transitions), 4),
        "digest": _digest(en, np.where(en, a.lo, 0), a.extents[a.code]),
        "compiled_kernels": integrate.COMPILED,
        "compiled_rhs": rhs == "compiled" and scots_vehicle.COMPILED,
    }


def worker_problem(which: str) -> dict:
    if which == "example-point":
        from synthesis.examples.robots import example_point_robot

        problem = example_point_robot()
        env_id = None
    else:
        env_id = ENV_IDS[which]
        import gymnasium

        try:
            import abocd_gym  # noqa: F401  (registers the ids)
        except ImportError as err:  # pragma: no cover - depends on the environments package
            return {"example": which, "error": f"abocd_gym not importable: {err}"}
        if env_id not in gymnasium.registry:
            return {"example": which, "error": f"{env_id} is not registered"}
        env = gymnasium.make(env_id)
        problem = env.unwrapped.control_problem
    from synthesis.abstraction.problem_abstraction import build_problem_abstraction

    t_cpu = time.process_time()
    t_wall = time.perf_counter()
    pa = build_problem_abstraction(problem)
    cpu_abs = time.process_time() - t_cpu
    fs = pa.to_finite_system()
    cpu = time.process_time() - t_cpu
    wall = time.perf_counter() - t_wall
    a = pa.abstraction
    return {
        "example": which,
        "env_id": env_id,
        "problem": problem.name,
        "grid": [int(v) for v in pa.grid.n],
        "eta": [float(v) for v in pa.grid.eta],
        "cells": a.n_cells,
        "inputs": a.n_inputs,
        "pairs": a.n_pairs,
        "enabled_pairs": int((a.code != 0).sum()),
        "integrations": a.meta["integrations"],
        "transitions": fs.n_transitions,
        "post_sizes": {str(k): v for k, v in a.post_size_histogram().items()},
        "observations": fs.n_observations,
        "propositions": list(fs.propositions),
        "initial_cells": int(len(fs.initial)),
        "abstraction_cpu_seconds": round(float(a.meta["cpu_seconds"]), 4),
        "maps_and_abstraction_cpu_seconds": round(cpu_abs, 4),
        "cpu_seconds": round(cpu, 4),
        "wall_seconds": round(wall, 4),
        "peak_rss_mib": round(_peak_rss_mib(), 1),
        "csr_mib": round((fs.succ_ptr.nbytes + fs.succ_idx.nbytes) / 2**20, 2),
    }


def _spawn(args: list[str]) -> dict:
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", *args]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _print_vehicle(rows: list[dict]) -> None:
    print("SCOTS v0.2 vehicle example (51 x 51 x 35 cells, 7 x 7 inputs), this API vs SCOTS")
    head = f"{'':30s}{'transitions':>13s}{'integrations':>14s}{'CPU s':>8s}{'wall s':>8s}"
    head += f"{'peak MiB':>10s}  post sizes"
    print(head)
    sizes = " ".join(f"{k}:{v}" for k, v in SCOTS["post_sizes"].items())
    print(
        f"{'SCOTS v0.2 (C++, -O3)':30s}{SCOTS['transitions']:>13,d}{SCOTS['integrations']:>14,d}"
        f"{SCOTS['cpu_seconds']:>8.2f}{'':>8s}{SCOTS['peak_rss_mib']:>10.0f}  {sizes}"
    )
    for r in rows:
        label = f"{r['path']} ({r['rhs']} rhs)"
        sizes = " ".join(f"{k}:{v}" for k, v in r["post_sizes"].items())
        print(
            f"{label:30s}{r['transitions']:>13,d}{r['integrations']:>14,d}{r['cpu_seconds']:>8.2f}"
            f"{r['wall_seconds']:>8.2f}{r['peak_rss_mib']:>10.1f}  {sizes}"
        )
    for r in rows:
        same = (
            r["transitions"] == SCOTS["transitions"]
            and {int(k): v for k, v in r["post_sizes"].items()} == SCOTS["post_sizes"]
        )
        print(
            f"  {r['path']:12s} {r['rhs']:5s}: matches SCOTS: {same}; "
            f"CPU {r['cpu_seconds'] / SCOTS['cpu_seconds']:.2f} x SCOTS, "
            f"peak RSS {r['peak_rss_mib'] / SCOTS['peak_rss_mib']:.2f} x SCOTS "
            f"(relation {r['relation_mib']} MiB, {r['bytes_per_transition']} B/transition, "
            f"process before abstraction {r['rss_before_mib']} MiB), digest {r['digest']}"
        )
    digests = {r["digest"] for r in rows}
    print(f"  all paths give the identical relation: {len(digests) == 1}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--example", default="scots-vehicle", choices=[*EXAMPLES, "all"])
    ap.add_argument("--json", help="write the figures to this JSON file")
    ap.add_argument("--plain-rhs", action="store_true", help="also time SCOTS's cos/sin rhs")
    ap.add_argument("--repeat", type=int, default=1, help="runs per measurement (best CPU kept)")
    ap.add_argument("--worker", nargs="+", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)

    if args.worker:
        kind = args.worker[0]
        res = (
            worker_vehicle(*args.worker[1:])
            if kind == "vehicle"
            else worker_problem(args.worker[1])
        )
        print(json.dumps(res))
        return 0

    examples = EXAMPLES if args.example == "all" else [args.example]
    report: dict[str, object] = {}
    for ex in examples:
        if ex == "scots-vehicle":
            runs = [("general", "compiled"), ("general", "numpy"), ("translation", "compiled")]
            if args.plain_rhs:
                runs.insert(2, ("general", "plain"))
            rows = []
            for path, rhs in runs:
                best = None
                for _ in range(max(1, args.repeat)):
                    r = _spawn(["vehicle", path, rhs])
                    if best is None or r["cpu_seconds"] < best["cpu_seconds"]:
                        best = r
                rows.append(best)
            _print_vehicle(rows)
            main_row = dict(rows[0])
            main_row["paths"] = rows
            main_row["scots"] = SCOTS
            main_row["identical_paths"] = len({r["digest"] for r in rows}) == 1
            report[ex] = main_row
        else:
            r = _spawn(["problem", ex])
            if "error" in r:
                print(f"{ex}: skipped ({r['error']})")
            else:
                print(
                    f"{ex} ({r['problem']}): grid {r['grid']} = {r['cells']:,d} cells, "
                    f"{r['inputs']} inputs, {r['transitions']:,d} transitions, "
                    f"{r['observations']} observations, props {r['propositions']}, "
                    f"{r['initial_cells']} initial cells; "
                    f"abstraction {r['abstraction_cpu_seconds']} s CPU, "
                    f"with maps and CSR {r['cpu_seconds']} s CPU / {r['wall_seconds']} s wall, "
                    f"peak RSS {r['peak_rss_mib']} MiB (CSR {r['csr_mib']} MiB)"
                )
            report[ex] = r
    if args.json:
        out = report[examples[0]] if len(examples) == 1 else report
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
