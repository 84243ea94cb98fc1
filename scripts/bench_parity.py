"""Our Zielonka solver against Spot's ``spot.solve_parity_game`` on random parity games.

Games: ``n`` positions, owner and priority (``0 .. d-1``) uniform, 1-3 successors each; max
parity, player 0 wins on even (Spot's game: player ``True`` is the one who wants its acceptance,
and the priority of a position goes on its outgoing edges, which keeps the winner of every
play). Spot solves the part reachable from the initial position, so a fresh initial position
with an edge to every position is added. The winning regions
must be equal; the table gives both times (Spot's includes building its game from the arrays).

    python scripts/bench_parity.py [--sizes 1000,10000] [--colours 6] [--seeds 3]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
import spot

from synthesis.engines.games.parity import zielonka


def random_game(n: int, d: int, rng: np.random.Generator):
    owner = rng.integers(0, 2, n).tolist()
    prio = rng.integers(0, d, n).tolist()
    succ = {v: sorted(set(rng.integers(0, n, int(rng.integers(1, 4))).tolist())) for v in range(n)}
    return owner, prio, succ


def spot_winners(owner, prio, succ, d: int) -> tuple[set[int], float]:
    t0 = time.perf_counter()
    g = spot.make_twa_graph(spot.make_bdd_dict())
    n = len(owner)
    g.new_states(n + 1)  # position n: a fresh start with an edge to every position, because
    g.set_acceptance(d, spot.acc_code.parity_max_even(d))  # Spot solves the reachable part only
    for v, ws in succ.items():
        for w in ws:
            g.new_edge(v, w, spot.buddy.bddtrue, [prio[v]])
    for w in range(n):
        g.new_edge(n, w, spot.buddy.bddtrue, [0])
    g.set_init_state(n)
    # Spot's player True is the one who wants the acceptance (max even): our player 0
    spot.set_state_players(g, [o == 0 for o in owner] + [False])
    spot.solve_parity_game(g)
    win = spot.get_state_winners(g)
    return {v for v in range(len(owner)) if win[v]}, time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1000,10000,50000")
    ap.add_argument("--colours", type=int, default=6)
    ap.add_argument("--seeds", type=int, default=3)
    args = ap.parse_args(argv)
    sys.setrecursionlimit(100_000)
    print(f"{'positions':>9s} {'seed':>4s} {'|W0|':>7s} {'zielonka s':>10s} {'spot s':>8s} agree")
    bad = 0
    for n in map(int, args.sizes.split(",")):
        for seed in range(args.seeds):
            owner, prio, succ = random_game(n, args.colours, np.random.default_rng(seed))
            pred: dict[int, list[int]] = {v: [] for v in range(n)}
            for v, ws in succ.items():
                for w in ws:
                    pred[w].append(v)
            t0 = time.perf_counter()
            w0, _, _, _ = zielonka(set(range(n)), owner, prio, succ, pred)
            tz = time.perf_counter() - t0
            s0, ts = spot_winners(owner, prio, succ, args.colours)
            bad += w0 != s0
            print(f"{n:9d} {seed:4d} {len(w0):7d} {tz:10.4f} {ts:8.4f} {w0 == s0}", flush=True)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
