"""The package's version (the runtime library reports its own; ``pycoop._abi`` compares them)."""
__version__ = "0.1.0"
