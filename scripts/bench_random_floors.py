"""Synthesis on seeded random floors that nobody tuned the engine to (issue 24).

    python scripts/bench_random_floors.py                        # seeds 0-59, knowledge, 60 s
    python scripts/bench_random_floors.py --seeds 0 1 2 --timeout 120 --max-memory 4G
    python scripts/bench_random_floors.py --replot               # table and plot from --out

Each seed's floor (:func:`abocd_gym.random_floors.random_floor`, the same as ``abocd
random-floor SEED``: 6 m x 6 m, 0.5 m tiles, a colouring of a random kind, regions and pillar
at random, edges on or off the grid) runs the certified pipeline for ``ABoCD-Tiles-v0`` with
that layout under a time and memory limit, in a child process, as
``scripts/bench_paper_layouts.py`` runs a layout (its :func:`run_one`: the same row, the same
peak-memory figure). The seeds are fixed here (:data:`SEEDS`); every one is reported, none is
selected. Per floor: kind, edges, cells, ambiguous cells, verdict, seconds, peak resident
memory, knowledge sets, positions, controller states and the certificate's verdict; then the
share decided, the share decided within the goal (60 s and 2 GiB resident), the median time
and a count per kind. Writes JSON (``--out``), markdown (``--md``) and a plot of time and memory
against the ambiguous share, coloured by verdict (``--plot``). ``--resume`` keeps the rows of
``--out`` and runs only the seeds it lacks.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import statistics
import sys
import tempfile
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_paper_layouts import (  # noqa: E402
    MARKERS,
    _fmt,
    _write_atomic,
    check_run_options,
    run_one,
)

ROOT = Path(__file__).resolve().parents[1]
SEEDS = tuple(range(60))
"""The benchmark's seeds: every one is run and reported."""
GOAL_SECONDS = 60.0
GOAL_MIB = 2048.0
KIND_MARKERS = {
    "random": "o",
    "periodic3": "^",
    "periodic3_plain": "v",
    "periodic4": "s",
    "periodic4_plain": "D",
    "patches": "P",
    "lookalike": "X",
}


def run_seed(seed: int, engine: str, timeout: float, max_memory: str, workdir: Path) -> dict:
    """The row of one seed's floor."""
    from abocd_gym.random_floors import floor_text, random_floor

    floor = random_floor(seed)
    path = workdir / f"{floor.name}.toml"
    path.write_text(floor_text(floor), encoding="utf-8")
    row = run_one(str(path), engine, timeout, max_memory, "ABoCD-Tiles-v0", workdir)
    row["layout"] = floor.name
    return {
        "seed": seed,
        "kind": floor.kind,
        "tile_edges": "on" if floor.on_grid else "off",
        "region_edges": "on" if floor.regions_on_grid else "off",
        **row,
    }


def decided(row: dict[str, Any]) -> bool:
    return row["verdict"] in ("certified", "unrealizable")


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Shares decided, within the goal, median time, and per kind."""
    n = len(rows)
    ok = [r for r in rows if decided(r)]
    goal = [r for r in ok if r["seconds"] <= GOAL_SECONDS and r["peak_mib"] <= GOAL_MIB]
    kinds: dict[str, dict[str, int]] = {}
    for r in rows:
        k = kinds.setdefault(r["kind"], {"floors": 0, "decided": 0})
        k["floors"] += 1
        k["decided"] += decided(r)
    return {
        "floors": n,
        "decided": len(ok),
        "certified": sum(r["verdict"] == "certified" for r in rows),
        "unrealizable": sum(r["verdict"] == "unrealizable" for r in rows),
        "decided_share": round(len(ok) / n, 3) if n else None,
        "within_goal": len(goal),
        "within_goal_share": round(len(goal) / n, 3) if n else None,
        "median_seconds": round(statistics.median(r["seconds"] for r in rows), 1) if n else None,
        "median_seconds_decided": (
            round(statistics.median(r["seconds"] for r in ok), 1) if ok else None
        ),
        "max_peak_mib_decided": max((r["peak_mib"] for r in ok), default=None),
        "kinds": kinds,
    }


def markdown(doc: dict[str, Any]) -> str:
    s = doc["summary"]
    lim = doc["limits"]
    out = [
        f"{s['decided']} of {s['floors']} floors decided ({s['certified']} certified, "
        f"{s['unrealizable']} unrealizable); {s['within_goal']} within {GOAL_SECONDS:g} s and "
        f"{GOAL_MIB / 1024:g} GiB resident; median {s['median_seconds']} s over all floors "
        f"({s['median_seconds_decided']} s over the decided). Limits {lim['timeout_s']:g} s, "
        f"{lim['max_memory']}; engine {doc['engine']}; {doc['date']}, load {doc['load']}.",
        "",
        "| kind | floors | decided |",
        "|---|---|---|",
        *(f"| {k} | {v['floors']} | {v['decided']} |" for k, v in sorted(s["kinds"].items())),
        "",
        "| seed | kind | tile / region edges | ambiguous | verdict | s | peak MiB | "
        "knowledge sets | positions | ctrl states | cert. |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in doc["rows"]:
        out.append(
            f"| {r['seed']} | {r['kind']} | {r['tile_edges']} / {r['region_edges']} | "
            f"{_fmt(r['ambiguous'])} ({100 * r['ambiguous_share']:.0f} %) | {r['verdict']} | "
            f"{_fmt(r['seconds'])} | {_fmt(r['peak_mib'])} | {_fmt(r['knowledge_sets'])} | "
            f"{_fmt(r['positions'])} | {_fmt(r['controller_states'])} | "
            f"{_fmt(r['certificate'])} |"
        )
    return "\n".join(out) + "\n"


def plot(doc: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = doc["rows"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
    for ax, key, label, goal in (
        (axes[0], "seconds", "wall time (s)", GOAL_SECONDS),
        (axes[1], "peak_mib", "peak resident memory (MiB)", GOAL_MIB),
    ):
        seen: set[str] = set()
        for r in rows:
            _, colour = MARKERS.get(r["verdict"], ("d", "tab:gray"))
            ax.scatter(
                100 * r["ambiguous_share"],
                r[key],
                marker=KIND_MARKERS.get(r["kind"], "d"),
                s=46,
                color=colour,
                alpha=0.85,
                label=None if r["verdict"] in seen else r["verdict"],
            )
            seen.add(r["verdict"])
        ax.axhline(goal, color="black", lw=0.8, ls="--")
        ax.set_xlabel(f"ambiguous cells (% of {rows[0]['cells'] if rows else 0:,})")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    kinds = [
        plt.Line2D([], [], marker=m, ls="", color="gray", label=k) for k, m in KIND_MARKERS.items()
    ]
    fig.legend(handles + kinds, labels + list(KIND_MARKERS), fontsize=7, loc="lower center", ncol=6)
    s, lim = doc["summary"], doc["limits"]
    fig.suptitle(
        f"{s['floors']} seeded random floors (6 m x 6 m, {rows[0]['cells'] if rows else 0:,} "
        f"cells): {s['decided']} decided, {s['within_goal']} within the goal (dashed); "
        f"limits {lim['timeout_s']:g} s, {lim['max_memory']}; {doc['date']}",
        fontsize=9,
    )
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    tmp.replace(path)


def _write(doc: dict[str, Any], args: argparse.Namespace) -> None:
    doc["rows"].sort(key=lambda r: r["seed"])
    doc["summary"] = summary(doc["rows"])
    _write_atomic(Path(args.out), json.dumps(doc, indent=1) + "\n")
    _write_atomic(Path(args.md), markdown(doc))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS), metavar="S")
    ap.add_argument("--engine", default="knowledge", help="engine of synthesis.engines.registry")
    ap.add_argument("--timeout", type=float, default=GOAL_SECONDS, help="seconds per floor")
    ap.add_argument("--max-memory", default="4G", help="memory cap per floor (e.g. 4G)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "img" / "random_floors.json"))
    ap.add_argument("--md", default=str(ROOT / "docs" / "img" / "random_floors.md"))
    ap.add_argument("--plot", default=str(ROOT / "docs" / "img" / "random_floors.png"))
    ap.add_argument("--keep", default=None, help="keep layouts, controllers, reports, logs here")
    ap.add_argument("--resume", action="store_true", help="keep --out's rows, run the others")
    ap.add_argument("--replot", action="store_true", help="only redraw from the rows in --out")
    args = ap.parse_args(argv)
    if args.replot:
        doc = json.loads(Path(args.out).read_text())
        _write(doc, args)
        plot(doc, Path(args.plot))
        return 0
    check_run_options(ap, [args.engine], args.max_memory, args.timeout)
    if any(s < 0 for s in args.seeds):
        ap.error("--seeds must be non-negative")
    doc: dict[str, Any] = {
        "engine": args.engine,
        "limits": {"timeout_s": args.timeout, "max_memory": args.max_memory},
        "date": dt.date.today().isoformat(),
        "load": "",
        "rows": [],
    }
    if args.resume and Path(args.out).is_file():
        old = json.loads(Path(args.out).read_text())
        if old.get("limits") == doc["limits"] and old.get("engine") == args.engine:
            doc["rows"] = [r for r in old["rows"] if r["seed"] in set(args.seeds)]
    done = {r["seed"] for r in doc["rows"]}
    todo = [s for s in dict.fromkeys(args.seeds) if s not in done]
    loads: list[float] = []
    with tempfile.TemporaryDirectory(prefix="random_floors_") as tmp:
        work = Path(args.keep) if args.keep else Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        for k, seed in enumerate(todo, 1):
            loads.append(os.getloadavg()[0])
            print(f"[{k}/{len(todo)}] seed {seed} ...", file=sys.stderr, flush=True)
            row = run_seed(seed, args.engine, args.timeout, args.max_memory, work)
            print(
                f"    {row['kind']}, {100 * row['ambiguous_share']:.0f} % ambiguous: "
                f"{row['verdict']} in {row['seconds']} s, {row['peak_mib']} MiB",
                file=sys.stderr,
                flush=True,
            )
            doc["rows"].append(row)
            doc["load"] = f"{min(loads):.1f}-{max(loads):.1f} (1-min average, before each floor)"
            _write(doc, args)  # after every floor: an interrupted run keeps what it measured
    _write(doc, args)
    plot(doc, Path(args.plot))
    print(markdown(doc).split("\n")[0], file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
