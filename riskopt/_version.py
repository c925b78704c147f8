"""riskopt's version, in a module of its own so that any layer can read it without importing the
whole package (``from riskopt._version import __version__``)."""

__version__ = "0.1.0"
