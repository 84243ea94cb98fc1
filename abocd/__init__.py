"""The ``abocd`` command line: synthesis, verification, training and comparison."""

__version__ = "0.1.0"
