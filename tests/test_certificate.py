"""The independent certificate check on small hand-made systems and controllers."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from synthesis.certificate import certify
from synthesis.controller.mealy import MealyMachine
from synthesis.finite_system import from_successor_lists

# Observations: C (start), A, B (which branch), D (the ambiguous junction), E (goal), F (crash)
C, A, B, D, E, F = range(6)
a, b, wait = range(3)
GOAL = 4
CRASH = 5
SPEC = "G !obstacle & G F goal"


def memory_system(*, disable_a_at_6: bool = False, may_obstacle_at: int | None = None):
    """A robot that must remember which branch it took to pass the junction safely.

    0 -> {1, 2} (disturbance) ; 1 -a-> 3 ; 2 -a-> 6 ; 3 and 6 both read D;
    at 3 input a reaches the goal (b crashes), at 6 input b reaches the goal (a crashes);
    the goal returns to 0. ``wait`` keeps every state where it is.
    """
    s = [
        [[1, 2], [1, 2], [0]],  # 0
        [[3], [3], [1]],  # 1
        [[6], [6], [2]],  # 2
        [[GOAL], [CRASH], [3]],  # 3 (junction, came from 1)
        [[0], [0], [4]],  # 4 goal
        [[CRASH], [CRASH], [CRASH]],  # 5 crash
        [[] if disable_a_at_6 else [CRASH], [GOAL], [6]],  # 6 (junction, came from 2)
    ]
    obs = np.zeros((7, 6), dtype=bool)
    for x, y in [(0, C), (1, A), (2, B), (3, D), (4, E), (5, F), (6, D)]:
        obs[x, y] = True
    props = ("goal", "obstacle")
    may = np.zeros((7, 2), dtype=bool)
    must = np.zeros((7, 2), dtype=bool)
    may[GOAL, 0] = must[GOAL, 0] = True
    may[CRASH, 1] = must[CRASH, 1] = True
    if may_obstacle_at is not None:
        may[may_obstacle_at, 1] = True
    return from_successor_lists(s, obs, props, may, must, [0])


def memory_controller() -> MealyMachine:
    """z = 0: came from A (or nothing yet); z = 1: came from B."""
    act = np.full((2, 6), -1)
    nxt = np.full((2, 6), -1)
    for z in (0, 1):
        act[z, C], nxt[z, C] = a, 0
        act[z, A], nxt[z, A] = a, 0
        act[z, B], nxt[z, B] = a, 1
        act[z, E], nxt[z, E] = a, 0
        act[z, F], nxt[z, F] = a, 0  # never reached by a good run
    act[0, D], nxt[0, D] = a, 0
    act[1, D], nxt[1, D] = b, 0
    return MealyMachine(2, 6, 0, act, nxt)


def _variant(**entries: tuple[int, int, int, int]) -> MealyMachine:
    m = memory_controller()
    act, nxt = m.action.copy(), m.next_state.copy()
    for _, (z, y, u, z2) in entries.items():
        act[z, y], nxt[z, y] = u, z2
    return MealyMachine(m.n_states, m.n_observations, m.initial, act, nxt)


def test_memory_controller_is_certified():
    cert = certify(memory_system(), memory_controller(), SPEC)
    assert cert.ok, cert.reason
    assert cert.blocked == [] and cert.counterexample is None
    # reachable pairs (x, z): (0,0) (1,0) (2,1) (3,0) (6,1) (4,0)
    assert cert.closed_loop_states == 6
    assert "certified" in cert.reason


def test_memoryless_controllers_all_fail():
    """Without memory no controller passes the junction: the example needs the 2 states."""
    sys_ = memory_system()
    for choice in itertools.product(range(3), repeat=6):
        m = MealyMachine(1, 6, 0, np.array(choice)[None], np.zeros((1, 6)))
        assert not certify(sys_, m, SPEC).ok


def test_flipped_input_gives_counterexample_reaching_obstacle():
    m = _variant(flip=(1, D, a, 0))  # at junction 6 apply a: crash
    cert = certify(memory_system(), m, SPEC)
    assert not cert.ok
    assert cert.blocked == []
    cex = cert.counterexample
    assert cex is not None and "obstacle" in cex["word"]
    steps = cex["prefix"] + cex["cycle"]
    assert any(s["x"] == CRASH for s in steps)
    _check_lasso(memory_system(), m, cex)


def test_flipped_input_onto_disabled_input_is_blocked():
    m = _variant(flip=(1, D, a, 0))
    cert = certify(memory_system(disable_a_at_6=True), m, SPEC)
    assert not cert.ok
    assert cert.blocked_total == 1
    bl = cert.blocked[0]
    assert (bl["x"], bl["z"], bl["y"], bl["u"]) == (6, 1, D, a)
    assert "not enabled" in bl["reason"] and "blocked" in cert.reason


def test_missing_entry_is_blocked():
    m = _variant(hole=(1, D, -1, -1))
    cert = certify(memory_system(), m, SPEC)
    assert not cert.ok
    assert [(e["x"], e["z"], e["y"]) for e in cert.blocked] == [(6, 1, D)]
    assert "undefined" in cert.blocked[0]["reason"]


def test_missing_memory_state_is_blocked():
    """The controller jumps to memory state 1 but defines nothing there."""
    m0 = memory_controller()
    act = np.vstack([m0.action, np.full((1, 6), -1)])
    nxt = np.vstack([m0.next_state, np.full((1, 6), -1)])
    act[0, B], nxt[0, B] = a, 2  # jump to the empty state 2
    m = MealyMachine(3, 6, 0, act, nxt)
    cert = certify(memory_system(), m, SPEC)
    assert not cert.ok
    assert any(e["z"] == 2 and e["y"] == D for e in cert.blocked)


def test_unreachable_holes_do_not_matter():
    m = _variant(hole=(1, E, -1, -1), hole2=(1, A, -1, -1), hole3=(1, C, -1, -1))
    assert certify(memory_system(), m, SPEC).ok


def test_input_out_of_range_is_blocked():
    m = _variant(bad=(1, D, 7, 0))
    cert = certify(memory_system(), m, SPEC)
    assert not cert.ok and "does not exist" in cert.blocked[0]["reason"]


def test_liveness_violation_found():
    m = _variant(w0=(0, C, wait, 0), w1=(1, C, wait, 0))
    cert = certify(memory_system(), m, SPEC)
    assert not cert.ok and cert.blocked == []
    cex = cert.counterexample
    assert cex["cycle"] and all(s["x"] == 0 for s in cex["cycle"])
    _check_lasso(memory_system(), m, cex)
    # the safety part alone holds for the waiting controller
    assert certify(memory_system(), m, "G !obstacle").ok


def test_may_predicate_counts_as_possible_violation():
    """A cell that only may be an obstacle must be avoided (the predicate map is a relation)."""
    cert = certify(memory_system(may_obstacle_at=3), memory_controller(), SPEC)
    assert not cert.ok and cert.counterexample is not None
    assert any(s["x"] == 3 for s in cert.counterexample["prefix"] + cert.counterexample["cycle"])
    # the same cell is fine for a formula that does not mention the obstacle
    assert certify(memory_system(may_obstacle_at=3), memory_controller(), "G F goal").ok


def test_must_predicate_satisfies_liveness_but_may_does_not():
    sys_ = memory_system()
    sys_.pred_must[GOAL, 0] = False  # the goal cell now only may be the goal
    cert = certify(sys_, memory_controller(), "G F goal")
    assert not cert.ok


def test_several_initial_states():
    sys_ = memory_system()
    sys_.initial = np.array([0, 3])  # starting at junction 3 in memory 0 is fine
    assert certify(sys_, memory_controller(), SPEC).ok
    sys_.initial = np.array([0, 6])  # at junction 6 memory 0 applies a and crashes
    cert = certify(sys_, memory_controller(), SPEC)
    assert not cert.ok
    steps = cert.counterexample["prefix"] + cert.counterexample["cycle"]
    assert steps[0]["x"] == 6 and any(s["x"] == CRASH for s in steps)
    _check_lasso(sys_, memory_controller(), cert.counterexample)


def test_observation_count_mismatch():
    m = MealyMachine(1, 3, 0, np.zeros((1, 3)), np.zeros((1, 3)))
    cert = certify(memory_system(), m, SPEC)
    assert not cert.ok and "observations" in cert.reason


def test_bad_formula_and_unknown_proposition():
    with pytest.raises(ValueError, match="cannot parse"):
        certify(memory_system(), memory_controller(), "G (")
    with pytest.raises(ValueError, match="pickup"):
        certify(memory_system(), memory_controller(), "G F pickup")


def test_word_semantics_letter_is_current_state():
    """``goal`` as first letter: true only if the initial state is the goal (x_0's valuation)."""
    sys_ = memory_system()
    assert not certify(sys_, memory_controller(), "goal").ok
    assert certify(sys_, memory_controller(), "!goal & X !goal & X X !goal & X X X goal").ok


def _reachable_may(sys_, m, p):
    """Brute force: some reachable closed-loop x may make proposition ``p`` true (or blocked)."""
    col = sys_.propositions.index(p)
    todo = [(int(x), m.initial) for x in sys_.initial]
    seen = set(todo)
    while todo:
        x, z = todo.pop()
        if sys_.pred_may[x, col]:
            return True
        for y in sys_.observation_set(x):
            u = m.action[z, y]
            if u < 0 or len(sys_.successors(x, u)) == 0:
                return True
            for x2 in sys_.successors(x, u):
                nxt = (int(x2), int(m.next_state[z, y]))
                if nxt not in seen:
                    seen.add(nxt)
                    todo.append(nxt)
    return False


def test_random_safety_against_brute_force():
    rng = np.random.default_rng(0)
    for trial in range(60):
        n, k, nu, nz = (
            rng.integers(2, 9),
            rng.integers(1, 4),
            rng.integers(1, 4),
            rng.integers(1, 4),
        )
        succ = [
            [
                [] if rng.random() < 0.1 else list(rng.choice(n, rng.integers(1, 3)))
                for _ in range(nu)
            ]
            for _ in range(n)
        ]
        obs = rng.random((n, k)) < 0.4
        obs[np.arange(n), rng.integers(0, k, n)] = True
        may = rng.random((n, 1)) < 0.2
        sys_ = from_successor_lists(succ, obs, ("bad",), may, None, [0])
        act = rng.integers(-1, nu, (nz, k)) if trial % 2 else rng.integers(0, nu, (nz, k))
        nxt = np.where(act < 0, -1, rng.integers(0, nz, (nz, k)))
        m = MealyMachine(int(nz), int(k), 0, act, nxt)
        cert = certify(sys_, m, "G !bad")
        assert cert.ok == (not _reachable_may(sys_, m, "bad")), trial


def _check_lasso(sys_, m, cex):
    """The counterexample is a real closed-loop lasso: each step is consistent."""
    steps = cex["prefix"] + cex["cycle"]
    for i, s in enumerate(steps):
        x, z, y, u = s["x"], s["z"], s["y"], s["u"]
        assert sys_.observations[x, y]
        assert m.action[z, y] == u
        nxt = steps[i + 1] if i + 1 < len(steps) else cex["cycle"][0]
        assert nxt["x"] in sys_.successors(x, u)
        assert nxt["z"] == m.next_state[z, y]


def test_certificate_shares_no_code_with_the_engines():
    """The check imports only numpy, Spot and the plain data classes."""
    import ast
    from pathlib import Path

    import synthesis.certificate as mod

    tree = ast.parse(Path(mod.__file__).read_text())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            imported.add(node.module)
    allowed = {"__future__", "time", "dataclasses", "typing", "numpy", "spot"}
    allowed |= {"synthesis.finite_system", "synthesis.controller.mealy"}
    assert imported <= allowed, imported - allowed


@pytest.mark.parametrize("goal_reached", [True, False])
def test_closed_loop_of_a_large_floor_and_controller(goal_reached: bool) -> None:
    """65,536 states and a 131,072-state controller: the pair space (8.6e9 pairs) is far too
    large for a table, the reached part is not, and the verdict and counts are exact."""
    n, n_z = 1 << 16, 1 << 17
    # a ring, one input, one observation, every state initial; "goal" holds in state 0 (or
    # nowhere)
    successors = [[[(x + 1) % n]] for x in range(n)]
    obs = np.ones((n, 1), dtype=bool)
    may = np.zeros((n, 2), dtype=bool)
    may[0, 0] = goal_reached
    system = from_successor_lists(successors, obs, ("goal", "obstacle"), may, may, range(n))
    # memory 0 -> 1 -> 1: pairs (x, 0) and (x, 1) are reached, the other memory states are not
    act = np.zeros((n_z, 1), dtype=np.int64)
    nxt = np.ones((n_z, 1), dtype=np.int64)
    cert = certify(system, MealyMachine(n_z, 1, 0, act, nxt), SPEC)
    assert cert.ok is goal_reached
    assert cert.closed_loop_states == 2 * n
    assert cert.closed_loop_edges == 2 * n
    if not goal_reached:
        assert cert.counterexample is not None
