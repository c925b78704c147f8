"""riskopt: risk-aware drone trajectory planning through risky zones."""
__version__ = "0.1.0"
