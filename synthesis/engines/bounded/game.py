"""Game UCAs: the universal co-Buchi automata over (observation, action) letters that bounded
synthesis solves, built from the ABoCD product (Def. 3) or from a plain LTL formula; and the
model check of a solution."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from synthesis.automata.product import ProductUCA
from synthesis.automata.scc import strongly_connected_components
from synthesis.controller.mealy import MealyMachine

Transition = tuple[int, bool]


@dataclass
class GameUCA:
    """A universal co-Buchi automaton over (observation, action) letters.

    ``delta(q, y, u)`` lists the transitions ``(q', rejecting)``; an empty list kills the run
    (it is accepted). ``possible(q, y)`` says whether observation ``y`` can occur in ``q``
    (in the closed loop; used to leave impossible entries of the controller undefined and
    to skip letters that kill the run anyway). ``y_independent`` lets the preparation share
    the transitions of a state across its possible observations (Def. 3's product).
    """

    n_states: int
    initial: tuple[int, ...]
    n_observations: int
    n_actions: int
    delta: Callable[[int, int, int], Sequence[Transition]]
    possible: Callable[[int, int], bool]
    name: str = ""
    y_independent: bool = False  # delta(q, y, u) is the same for every y possible in q


def game_from_product(prod: ProductUCA) -> GameUCA:
    """The product UCA of Def. 3 as a game UCA: observations ``y``, actions ``u``."""
    return GameUCA(
        n_states=prod.n_states,
        initial=tuple(prod.initial),
        n_observations=prod.n_observations,
        n_actions=prod.n_inputs,
        delta=prod.delta,
        possible=prod.possible,
        name="product",
        y_independent=True,
    )


# ---------------------------------------------------------------------------------------------
# Cubes over the action bits


def check_model(game: GameUCA, mealy: MealyMachine) -> tuple[bool, str]:
    """Whether every run of ``game`` on every closed-loop word of ``mealy`` is accepted.

    Explores the reachable (automaton state, memory) pairs; fails if an undefined entry is
    reached, a bad (rejecting-sink) state is reached, or a rejecting transition lies on a cycle.
    """
    start = [(q, mealy.initial) for q in dict.fromkeys(game.initial)]
    index: dict[tuple[int, int], int] = {p: i for i, p in enumerate(start)}
    order = list(start)
    edges: list[list[tuple[int, bool]]] = []
    i = 0
    while i < len(order):
        q, z = order[i]
        i += 1
        out: list[tuple[int, bool]] = []
        for y in range(game.n_observations):
            if not game.possible(q, y):
                continue
            u = int(mealy.action[z, y])
            if u < 0:
                return False, f"controller undefined at memory {z}, observation {y} (state {q})"
            z2 = int(mealy.next_state[z, y])
            for q2, rej in game.delta(q, y, u):
                p = (q2, z2)
                j = index.get(p)
                if j is None:
                    j = len(order)
                    index[p] = j
                    order.append(p)
                out.append((j, bool(rej)))
        edges.append(out)
    adj = [sorted({j for j, _ in e}) for e in edges]
    comp = strongly_connected_components(len(order), adj)
    for a, e in enumerate(edges):
        for b, rej in e:
            if rej and comp[a] == comp[b]:
                qa, za = order[a]
                return False, f"rejecting cycle through state {qa} with memory {za}"
    return True, f"{len(order)} closed-loop pairs, no rejecting cycle"


# ---------------------------------------------------------------------------------------------
# Search over n
# ---------------------------------------------------------------------------------------------
