"""Stage 1, the abstraction (paper Sec. IV, Thm. 2): from a control problem to a finite system.

- :mod:`~synthesis.abstraction.grid`: SCOTS v0.2's uniform grid (cells, ids, periodic dims);
- :mod:`~synthesis.abstraction.integrate`: RK4 for vectorised right-hand sides, with the
  compiled stage updates of ``_kernels.c`` (numpy fallback, the same bits);
- :mod:`~synthesis.abstraction.growth`: growth bounds (Lipschitz, or a closed form);
- :mod:`~synthesis.abstraction.boxes`: SCOTS's box arithmetic for successor sets;
- :mod:`~synthesis.abstraction.relation`: :func:`abstract`, the transition relation in box form;
- :mod:`~synthesis.abstraction.maps`: the observation map ``H^`` and the predicate map;
- :mod:`~synthesis.abstraction.problem_abstraction`: :func:`abstract_problem`, all of the above
  for a :class:`synthesis.problem.ControlProblem`, giving a :class:`synthesis.FiniteSystem`.
"""
