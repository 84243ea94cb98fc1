"""Stage 2, the task automata (Spot) and the product UCA of Def. 3.

- :mod:`~synthesis.automata.ltl`: parsing LTL formulas, direct evaluation on lasso words;
- :mod:`~synthesis.automata.explicit`: automata with enumerated letters, lasso acceptance;
- :mod:`~synthesis.automata.translate`: Spot translations: the universal co-Buchi automaton,
  Buchi and deterministic Buchi automata;
- :mod:`~synthesis.automata.monitor`: the reward machine of the environments;
- :mod:`~synthesis.automata.hoa`: HOA input and output;
- :mod:`~synthesis.automata.scc`: strongly connected components;
- :mod:`~synthesis.automata.product`: the product UCA of Def. 3 (``def:synthUCA``).
"""
