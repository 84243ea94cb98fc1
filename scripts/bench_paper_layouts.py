"""The paper-form layout family (issue 13): synthesis per layout under a time and memory limit.

    python scripts/bench_paper_layouts.py                          # the whole family, knowledge
    python scripts/bench_paper_layouts.py --engine knowledge --engine sat --timeout 120 \\
        --max-memory 4G --layouts paper3x3 paper4x4_ongrid

Each layout (``abocd_gym/layouts/paper_*.toml``, written by ``scripts/make_paper_layouts.py``)
runs the certified pipeline for ``ABoCD-Tiles-v0`` with that layout, engine E, timeout T and
memory cap M (what ``abocd synthesize ABoCD-Tiles-v0 --layout L --engine E --timeout T
--max-memory M`` runs) in a child process of the library (:func:`synthesis.pipeline.start_pipeline`,
a fresh interpreter whose resident set is capped), so running out of memory or time is a row
``undecided: memory`` / ``undecided: timeout``, not a crash of this script. Per layout and
engine it records: cells, transitions, ambiguous cells (observation / predicate,
:mod:`abocd_gym.ambiguity`), verdict, seconds, peak memory, full-observation winning pairs,
knowledge sets, positions, controller states, controller file size and the certificate's
verdict. Peak memory is the child's peak resident set: ``getrusage(RUSAGE_SELF).ru_maxrss`` in
the child, which reports it whenever it grew by 4 MiB and when it finishes (a child killed at
the deadline or the cap: its last report, at most 4 MiB low). The child is spawned, not
forked, so the figure holds the interpreter, the synthesis libraries and the environment
package the problem's dynamics come from (Gymnasium with it), but nothing of this script's own
memory (its ambiguity counts); rows written before the pipeline became a library measured the
whole ``abocd synthesize`` process tree from ``wait4``, which held the same libraries.
``exit_code`` is the code ``abocd synthesize`` exits with for that verdict.
Writes JSON (``--out``), a markdown table (``--md``) and a plot of time and memory
against cells, one marker per verdict (``--plot``). One progress line per layout on stderr.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
FAMILY = (
    "paper3x3_ongrid",
    "paper3x3",
    "paper4x4_ongrid",
    "paper4x4",
    "paper4x4_strip",
    "paper8x4",
    "paper8x4_lookalike",
    "paper6x6_ongrid",
    "paper6x6",
)
MARKERS = {
    "certified": ("o", "tab:green"),
    "unrealizable": ("s", "tab:blue"),
    "undecided: timeout": ("X", "tab:orange"),
    "undecided: memory": ("v", "tab:red"),
}


def _verdict(code: int, report: dict[str, Any] | None) -> str:
    if report is None:
        return f"error (exit {code})"
    stopped = report.get("stopped")
    if stopped in ("timeout", "memory"):
        return f"undecided: {stopped}"
    if stopped:
        return f"undecided: {stopped}"
    if report.get("certified"):
        return "certified"
    real = report.get("realizable")
    if real is False:
        return "unrealizable"
    if real is True:
        return "certificate failed"
    why = (report.get("engine_report") or {}).get("stopped")
    return f"undecided: {why}" if why else "undecided"


def _exit_code(verdict: str) -> int:
    """The exit code of ``abocd synthesize`` for a verdict of the pipeline."""
    return {"certified": 0, "memory": 3, "error": 2}.get(verdict, 1)


def file_stem(layout: str) -> str:
    """The name the files of ``layout`` (a built-in name or a TOML path) get in the work folder:
    a path's file name without ``.toml``, so that they land in that folder, never beside the
    TOML file."""
    return Path(layout).stem if layout.endswith(".toml") or os.sep in layout else layout


def work_files(layout: str, engine: str, workdir: Path) -> tuple[Path, Path, Path]:
    """The controller file, report and log of one run, all in ``workdir``."""
    stem = f"{file_stem(layout)}.{engine}"
    return (
        workdir / f"{stem}.controller.json",
        workdir / f"{stem}.report.json",
        workdir / f"{stem}.log",
    )


def run_one(
    layout: str, engine: str, timeout: float, max_memory: str, env_id: str, workdir: Path
) -> dict[str, Any]:
    """One run of the certified pipeline in a child process; the row of the table."""
    import gymnasium as gym

    from abocd_gym.ambiguity import layout_ambiguity
    from abocd_gym.fingerprint import layout_sha256
    from synthesis.limits import parse_memory
    from synthesis.pipeline import ProblemOrigin, SynthesisOptions, print_progress, start_pipeline

    amb = layout_ambiguity(layout, env_id)
    ctrl, rep, log = work_files(layout, engine, workdir)
    for p in (ctrl, rep):
        p.unlink(missing_ok=True)
    log.write_text("")
    origin = ProblemOrigin.of_environment(env_id, layout=layout, hash_layout=layout_sha256)
    env = gym.make(env_id, **origin.make_kwargs())
    problem = env.unwrapped.control_problem
    env.close()
    options = SynthesisOptions(
        engine=engine, timeout_s=timeout, max_memory=parse_memory(max_memory)
    )
    t0 = time.perf_counter()
    outcome = start_pipeline(
        problem,
        options,
        controller_path=ctrl,
        report_path=rep,
        origin=origin,
        progress=print_progress,
        log_path=log,
    ).wait()
    seconds = time.perf_counter() - t0
    code = _exit_code(outcome.verdict)
    report = json.loads(rep.read_text()) if rep.is_file() else None
    eng = (report or {}).get("engine_report") or {}
    cert = (report or {}).get("certificate") or {}
    row: dict[str, Any] = {
        "layout": layout,
        "engine": engine,
        "cells": amb["cells"],
        "transitions": amb["transitions"],
        "initial_cells": amb["initial_cells"],
        "observation_ambiguous": amb["observation_ambiguous"],
        "predicate_ambiguous": amb["predicate_ambiguous"],
        "ambiguous": amb["ambiguous"],
        "ambiguous_share": amb["ambiguous_share"],
        "verdict": _verdict(code, report),
        "exit_code": code,
        "seconds": round(seconds, 1),
        "synthesis_seconds": (report or {}).get("synthesis_seconds"),
        # the child's own peak resident set, as it reported it (see the module docstring)
        "peak_mib": round(outcome.limits.peak_rss_bytes / 2**20, 1),
        "full_observation_winning_pairs": eng.get("full_observation_winning_pairs"),
        "product_pairs": eng.get("product_pairs"),
        "knowledge_sets": eng.get("knowledge_sets"),
        "positions": eng.get("positions"),
        "max_knowledge": eng.get("max_knowledge"),
        "controller_states": (report or {}).get("controller_states"),
        "controller_bytes": ctrl.stat().st_size if ctrl.is_file() else None,
        "certificate": (cert.get("reason") or "").split(":")[0] or None,
        "stage": (report or {}).get("stage"),
        "limits": {"timeout_s": timeout, "max_memory": max_memory},
    }
    if report is None:
        row["log_tail"] = log.read_text(errors="replace")[-600:]
    return row


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:,.1f}"
    if isinstance(v, int):
        return f"{v:,}"
    return str(v)


def markdown(rows: list[dict[str, Any]]) -> str:
    head = (
        "| layout | engine | cells | ambiguous (obs. / pred.) | verdict | s | peak MiB | "
        "full-obs. win pairs | knowledge sets | positions | ctrl states | file | cert. |"
    )
    out = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        size = r["controller_bytes"]
        out.append(
            f"| {r['layout']} | {r['engine']} | {_fmt(r['cells'])} | {_fmt(r['ambiguous'])} "
            f"({100 * r['ambiguous_share']:.0f} %: {_fmt(r['observation_ambiguous'])} / "
            f"{_fmt(r['predicate_ambiguous'])}) | {r['verdict']} | {_fmt(r['seconds'])} | "
            f"{_fmt(r['peak_mib'])} | {_fmt(r['full_observation_winning_pairs'])} | "
            f"{_fmt(r['knowledge_sets'])} | {_fmt(r['positions'])} | "
            f"{_fmt(r['controller_states'])} | "
            f"{'-' if size is None else f'{size / 2**20:.2f} MB'} | {_fmt(r['certificate'])} |"
        )
    return "\n".join(out) + "\n"


def plot(rows: list[dict[str, Any]], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, key, label in (
        (axes[0], "seconds", "wall time (s)"),
        (axes[1], "peak_mib", "peak memory (MiB)"),
    ):
        seen: set[str] = set()
        for i, r in enumerate(rows):
            marker, colour = MARKERS.get(r["verdict"], ("d", "tab:gray"))
            filled = r["engine"] == "knowledge"
            lab = f"{r['verdict']} ({r['engine']})"
            ax.scatter(
                r["cells"],
                r[key],
                marker=marker,
                s=60,
                facecolors=colour if filled else "none",
                edgecolors=colour,
                label=None if lab in seen else lab,
            )
            seen.add(lab)
            if not filled:  # the other engines' points carry no label (the first one's do)
                continue
            ax.annotate(
                r["layout"].replace("paper", ""),
                (r["cells"], r[key]),
                textcoords="offset points",
                xytext=(6, 4) if i % 2 else (-6, -10),
                ha="left" if i % 2 else "right",
                fontsize=7,
            )
        ax.set_xlabel("cells")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    lim = rows[0]["limits"] if rows else {}
    axes[0].axhline(lim.get("timeout_s", 0), color="tab:orange", lw=0.8, ls="--")
    handles, labels = axes[1].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="lower center", ncol=max(1, len(labels)))
    fig.suptitle(title, fontsize=9)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    tmp.replace(path)


def _title(doc: dict[str, Any]) -> str:
    lim = doc["limits"]
    return (
        f"{doc['env']} robot on the paper layouts; limits {lim['timeout_s']:g} s, "
        f"{lim['max_memory']} per run; {doc['date']}"
    )


def _write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


def check_run_options(
    ap: argparse.ArgumentParser, engines: list[str], max_memory: str, timeout: float
) -> None:
    """Refuse (``ap.error``) an unknown engine, a bad memory size or a timeout that is not
    positive."""
    from synthesis.engines.registry import ENGINES
    from synthesis.limits import parse_memory

    for e in engines:
        if e not in ENGINES:
            ap.error(f"unknown engine {e!r}; known: {', '.join(sorted(ENGINES))}")
    try:
        parse_memory(max_memory)
    except ValueError as exc:
        ap.error(str(exc))
    if not (timeout > 0):
        ap.error("--timeout must be positive")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument(
        "--layouts",
        nargs="+",
        default=list(FAMILY),
        metavar="L",
        help="built-in layout names or TOML files (default: the paper family)",
    )
    ap.add_argument(
        "--engine",
        action="append",
        default=None,
        help="engine(s) of synthesis.engines.registry (repeatable; default knowledge)",
    )
    ap.add_argument("--env", default="ABoCD-Tiles-v0", help="the robot, sensor and task")
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds per run")
    ap.add_argument("--max-memory", default="4G", help="memory cap per run (e.g. 4G)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "img" / "paper_layouts.json"))
    ap.add_argument("--md", default=str(ROOT / "docs" / "img" / "paper_layouts.md"))
    ap.add_argument("--plot", default=str(ROOT / "docs" / "img" / "paper_layouts.png"))
    ap.add_argument("--keep", default=None, help="keep controllers, reports, logs in this folder")
    ap.add_argument(
        "--append",
        action="store_true",
        help="keep the rows of --out for other (layout, engine) pairs",
    )
    ap.add_argument(
        "--replot", action="store_true", help="only redraw --plot and --md from the rows in --out"
    )
    args = ap.parse_args(argv)
    if args.replot:
        doc = json.loads(Path(args.out).read_text())
        _write_atomic(Path(args.md), markdown(doc["rows"]))
        plot(doc["rows"], Path(args.plot), _title(doc))
        return 0
    engines = args.engine or ["knowledge"]
    check_run_options(ap, engines, args.max_memory, args.timeout)
    stems = [file_stem(layout) for layout in args.layouts]
    same = sorted({s for s in stems if stems.count(s) > 1})
    if same:
        ap.error(f"--layouts: two layouts would share the files of {', '.join(same)}; rename one")
    if args.keep and Path(args.keep).exists() and not Path(args.keep).is_dir():
        ap.error(f"--keep {args.keep} is not a folder")
    rows: list[dict[str, Any]] = []
    total = len(args.layouts) * len(engines)
    with tempfile.TemporaryDirectory(prefix="paper_layouts_") as tmp:
        work = Path(args.keep) if args.keep else Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        k = 0
        for layout in args.layouts:
            for engine in engines:
                k += 1
                print(f"[{k}/{total}] {layout} --engine {engine} ...", file=sys.stderr, flush=True)
                r = run_one(layout, engine, args.timeout, args.max_memory, args.env, work)
                rows.append(r)
                print(
                    f"[{k}/{total}] {layout} {engine}: {r['cells']} cells, "
                    f"{100 * r['ambiguous_share']:.0f} % ambiguous, {r['verdict']}, "
                    f"{r['seconds']} s, {r['peak_mib']} MiB, "
                    f"{_fmt(r['controller_states'])} controller states",
                    file=sys.stderr,
                    flush=True,
                )
    command = " ".join(["scripts/bench_paper_layouts.py", *(argv or sys.argv[1:])])
    commands = [command]
    if args.append and Path(args.out).is_file():
        old = json.loads(Path(args.out).read_text())
        done = {(r["layout"], r["engine"]) for r in rows}
        rows = [r for r in old["rows"] if (r["layout"], r["engine"]) not in done] + rows
        commands = old.get("commands", [old.get("command")]) + commands
    doc = {
        "command": command,
        "commands": commands,
        "env": args.env,
        "limits": {"timeout_s": args.timeout, "max_memory": args.max_memory},
        "machine": {"cpus": os.cpu_count(), "load_average": list(os.getloadavg())},
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "rows": rows,
    }
    _write_atomic(Path(args.out), json.dumps(doc, indent=1))
    table = markdown(rows)
    _write_atomic(Path(args.md), table)
    plot(rows, Path(args.plot), _title(doc))
    print(table)
    print(f"wrote {args.out}, {args.md}, {args.plot}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
