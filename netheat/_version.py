"""The package version (one place; netheat.__version__ and netheat --version read it)."""

__version__ = "0.1.0"
