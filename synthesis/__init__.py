"""The ABoCD synthesizer: grid abstraction, task automata, output-feedback synthesis, certificates.

This package is the core library; it does not import Gymnasium.
"""
