"""The version of haulcli, the one place it is written (the package and every output
that records it import it from here)."""

__version__ = "0.1.0"
