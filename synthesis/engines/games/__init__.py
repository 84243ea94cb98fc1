"""Game solvers on explicit graphs, shared by the engines: Buchi (compiled), parity (Zielonka)."""
