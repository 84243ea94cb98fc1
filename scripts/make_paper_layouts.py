"""Write the paper-form layout family (``abocd_gym/layouts/paper_*.toml``, issue 13).

The paper's Fig. 1 form: floor tiles larger than the abstraction's cells (0.5 m tiles are 4 x 4
cells at eta = 0.125 m, and 1 m tiles), tile edges, arena and task regions off the abstraction
grid (whose cell edges lie at 0.0625 + k * 0.125), so that a large share of the cells meets two
tiles (a non-deterministic observation map H^) or cuts a region (a non-deterministic predicate
map P^). Every layout has the quarter-turn unicycle of ``ABoCD-Tiles-v0`` and its task
``G !obstacle & G F pickup & G F dropoff``::

    python scripts/make_paper_layouts.py            # (re)write the family
    python scripts/make_paper_layouts.py --check    # exit 1 if a shipped file differs
    python scripts/make_paper_layouts.py --size 16 16 --out /tmp   # one larger floor, not shipped

``--size W H`` writes one floor of the family's form (0.5 m tiles, edges and regions off the
grid) at W m x H m, named ``paperWxH``, into ``--out``: ``--size 16 16`` is the 65,536-cell
floor of issue 24, which is not shipped (a layout is data the environment digest covers).

Members: four sizes (3 x 3, 4 x 4, 6 x 6 and 8 x 4 m), on-grid and off-grid variants of the same
floor, a floor strip without tiles, and two look-alike halves (unrealizable by construction:
see :func:`abocd_gym.paper_layouts.lookalike_regions`). The ambiguous share of each is measured
by ``python -m abocd_gym.ambiguity`` and ``scripts/bench_paper_layouts.py``. The generator is
:mod:`abocd_gym.paper_layouts`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from abocd_gym.paper_layouts import LAYOUT_DIR, OFF_GRID, Member, stale_layouts, text, write_family


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--check", action="store_true", help="only compare with the shipped files")
    ap.add_argument("--out", default=str(LAYOUT_DIR), help="folder to write into")
    ap.add_argument(
        "--size",
        nargs=2,
        type=float,
        metavar=("W", "H"),
        help="write one floor of the family's form at W m x H m instead of the family",
    )
    args = ap.parse_args()
    if args.size is not None:
        w, h = args.size
        if not (w >= 3 and h >= 3 and (2 * w).is_integer() and (2 * h).is_integer()):
            ap.error(f"--size needs two multiples of 0.5 m, each at least 3 m, not {w:g} {h:g}")
        name = f"paper{w:g}x{h:g}"
        member = Member(
            name,
            f"unicycle on {w:g} m x {h:g} m, 0.5 m tiles off the grid, regions off it",
            (w, h),
            0.5,
            OFF_GRID,
        )
        out = Path(args.out)
        if not out.is_dir():
            ap.error(f"--out {out} is not a folder")
        path = out / f"{name}.toml"
        part = path.with_name(path.name + ".part")
        part.write_text(text(member))
        part.replace(path)  # whole or not at all
        print(f"wrote {path}", file=sys.stderr)
        return 0
    if args.check:
        stale = stale_layouts(Path(args.out))
        if stale:
            print(
                f"out of date: {', '.join(stale)} (run scripts/make_paper_layouts.py)",
                file=sys.stderr,
            )
            return 1
        return 0
    for path in write_family(Path(args.out)):
        print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
