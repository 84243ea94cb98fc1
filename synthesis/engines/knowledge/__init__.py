"""Output-feedback synthesis by a knowledge game with Miyano-Hayashi breakpoints.

For a task that a deterministic Buchi automaton ``D`` expresses (Manna-Pnueli class recurrence
or below: safety, reachability, recurrence, response), the output-feedback problem on a finite
system ``S^`` is turned into a Buchi game with *perfect* information whose positions are pairs
``(K, O)``; no bound on the controller's memory is needed and the verdict is exact.

Semantics (the same as :mod:`synthesis.certificate` and the SAT engine)
-----------------------------------------------------------------------
The closed loop starts in some ``x0`` of ``X^_0``. At step ``k`` the controller observes some
``y_k`` in ``H^(x_k)``, applies ``u_k`` (which must be enabled in ``x_k``) and the system moves to
some ``x_{k+1}`` in ``F^(x_k, u_k)``. The task word is ``v_0 v_1 ...`` with ``v_k`` any valuation
of ``x_k`` (every one must be fine), read by ``D`` on the transition out of step ``k``.

Knowledge. A *pair* ``e = x * |D| + q`` is a cell with the ``D``-state reached *before* reading
the cell's valuation. After the observations ``y_0 .. y_k`` and inputs ``u_0 .. u_{k-1}`` the
controller's knowledge ``K`` is the set of pairs ``(x_k, q_k)`` of all runs of ``S^ x D``
consistent with them:

- initially, for the first observation ``y0``: ``K0 = {(x0, q0) : x0 in X^_0, y0 in H^(x0)}``;
- the *post* of ``K`` under ``u`` is ``{(x', D(q, v)) : (x, q) in K, v a valuation of x,
  x' in F^(x, u)}``; the transition ``q -> D(q, v)`` is accepting or not;
- the next observation ``y'`` keeps the pairs whose cell may emit it:
  ``K' = {(x', q') in post : y' in H^(x')}`` (the environment chooses any ``y'`` with ``K'``
  non-empty).

``u`` is allowed in ``K`` only if it is enabled in every cell of ``K`` (Def. ``IBlock``).

Breakpoints (Miyano-Hayashi). ``O`` is the subset of ``K`` of the runs that have not taken an
accepting transition since the last breakpoint: ``O' = {(x', q') : (x, q) in S, q -> q' not
accepting, ...}`` filtered by ``y'`` like ``K'``, where ``S = O`` if ``O`` is non-empty and
``S = K`` if ``O`` is empty (a breakpoint: every run owes an acceptance again). The initial
position has ``O0 = K0``. Every run of the closed loop takes infinitely many accepting
transitions iff ``O`` is empty infinitely often (Konig's lemma on the finitely branching DAG
of runs), so the controller wins iff it wins the Buchi game "visit positions with ``O`` empty
infinitely often" played on positions ``(K, O)``: the controller picks an allowed input, the
environment picks the next observation.

Soundness of the shortcuts used:

- Full-observation pruning. A pair that loses the full-observation game on ``S^ x D`` (the
  controller sees the cell) loses in every knowledge that contains it, so inputs that can lead
  some pair of ``K`` into such a pair are never offered. This also removes every run that
  reaches the rejecting sink of ``D``.
- Subsumption. If ``K`` loses, every ``K'' >= K`` loses (the runs of ``K`` are among those of
  ``K''``); the winning of ``(K, O)`` does not depend on ``O`` (Buchi is prefix-independent).
  Positions whose knowledge contains a knowledge proved losing are not expanded.
- Partial exploration. The explored part is solved with unexplored positions counted as winning
  (then a loss of the initial position is real) and as losing (then a win is real).

- Hulls (``knowledge="hull"``, :mod:`synthesis.engines.knowledge.hull`). On a grid abstraction
  the knowledge after each observation may be replaced by its box hull per (heading, automaton
  state), kept to full-observation winning pairs that may emit the observation: a superset, so
  a win is real; a loss proves nothing and the exact game is played next.

Exploration. Each round solves the optimistic game (frontier = winning) and follows its
strategy from the initial position; the frontier positions that strategy reaches are expanded
(cheapest first: the strategy minimises the worst-case cost of reaching an accepting or frontier
position). A frontier position costs ``frontier_weight * |K|`` (``heuristic="size"``) or the
largest full-observation distance of its owing runs to their next accepting transition, an
admissible bound, plus ``|K| // frontier_weight`` (``heuristic="distance"``). With
``batch_fraction > 0`` the cheapest successors of the expanded positions are expanded
speculatively as well. ``"auto"`` picks hulls, the distance heuristic and no speculation for a
colour sensor (few observations) on a grid where some cell reads several colours; exact
knowledge, the size heuristic and batches of a quarter otherwise, except that a colour sensor on
a grid moves on to hulls when the exact game has not closed within
``EXACT_FIRST_POSITIONS`` positions (:mod:`synthesis.engines.knowledge.solve`). The search
stops as soon as the initial position is decided. Positions are interned in one flat hashed
arena (:mod:`synthesis.engines.knowledge.store`).

Controller. The memory of the extracted Mealy machine is the position the controller is in after
its move (``(K, O)`` and input); on an observation it moves to the next position and outputs the
strategy's input there. The machine is then minimised (:mod:`synthesis.controller.minimize`).

Tasks without a deterministic Buchi automaton go to the knowledge-counting safety game of
:mod:`synthesis.engines.knowledge.counting` (route ``"counting"``).

The same Buchi solver (:mod:`synthesis.engines.games.buchi`) decides plain LTL synthesis
(:mod:`synthesis.engines.ltlsynt.knowledge`): full
observation, so the knowledge is a single automaton state; formulas without a DBA are solved on
Spot's deterministic parity automaton with Zielonka's algorithm (route ``"parity"``).

Modules: :mod:`~synthesis.engines.knowledge.tables` (the automaton as CSR tables),
:mod:`~synthesis.engines.knowledge.product` (``S^ x D`` and the full-observation pre-pass),
:mod:`~synthesis.engines.knowledge.game` (positions, expansion, strategy),
:mod:`~synthesis.engines.knowledge.expand` (the compiled successor kernel),
:mod:`~synthesis.engines.knowledge.hull` (box hulls), :mod:`~synthesis.engines.knowledge.store`
(the position arena),
:mod:`~synthesis.engines.knowledge.explore` (the exploration rounds),
:mod:`~synthesis.engines.knowledge.solve` (the engine's entry point),
:mod:`~synthesis.engines.knowledge.counting` (the counting game).
"""
