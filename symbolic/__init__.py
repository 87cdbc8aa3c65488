"""Build-time symbolic derivation (CasADi SX) of the two-arm closed-chain model.

Nothing here is imported by :mod:`pycoop` at run time; ``pycoop generate`` imports
:mod:`symbolic.codegen` lazily and writes ``generated/``.
"""
