"""Example problems for tests, benchmarks and demos (not part of the pipeline).

- :mod:`~synthesis.examples.scots_vehicle`: SCOTS v0.2's vehicle, the abstraction benchmark;
- :mod:`~synthesis.examples.robots`: a small point robot and a unicycle as control problems;
- :mod:`~synthesis.examples.grid_robot`: random toy grid worlds built directly as finite systems.
"""
