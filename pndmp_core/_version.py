"""The package version (one place; model files record it)."""
__version__ = "0.1.0"
