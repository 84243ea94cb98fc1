"""The ``abocd`` command line: synthesis, verification, training and comparison."""
