"""Stage 4, the controller: the Mealy model, its refinement to the robot, its file.

- :mod:`~synthesis.controller.mealy`: :class:`MealyMachine`, the model ``M`` an engine returns;
- :mod:`~synthesis.controller.minimize`: reachable part and minimisation of Mealy machines;
- :mod:`~synthesis.controller.refinement`: the controller of Def. 5 (``def:MtoCa``) and its
  refinement to the real robot (Thm. 1, ``thm:ABoCD``), with the quantiser ``gamma``;
- :mod:`~synthesis.controller.sparse`, :mod:`~synthesis.controller.tree`: compact forms (the
  defined entries only; exact decision trees over the observation coordinates);
- :mod:`~synthesis.controller.packed`, :mod:`~synthesis.controller.stored`: integer arrays in
  JSON (zlib + base64) and the three encodings of the model in a file;
- :mod:`~synthesis.controller.file_format`: the versioned, checksummed JSON controller file;
- :mod:`~synthesis.controller.load`: a saved controller, checked and bound to an environment.
"""
