"""Stage 3, the synthesis engines: from a finite system and a formula to a Mealy model.

- :mod:`~synthesis.engines.registry`: the engines by name (``--engine``) and :func:`synthesize`;
- :mod:`~synthesis.engines.knowledge`: the knowledge game with breakpoints (default engine), and
  the counting game for tasks without a deterministic Buchi automaton;
- :mod:`~synthesis.engines.bounded`: bounded synthesis with SAT over the product UCA (``sat``);
- :mod:`~synthesis.engines.games`: game solvers the engines share (Buchi, parity);
- :mod:`~synthesis.engines.ltlsynt`: plain LTL synthesis (SYNTCOMP style) on the same cores;
- :mod:`~synthesis.engines.result`: :class:`SynthesisResult`, what every engine returns.
"""
