"""The package version (one place: the package, the MJCF banner and the provenance read it)."""

__version__ = "0.1.0"
