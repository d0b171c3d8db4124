"""Outputs: figures, the self-contained viewer page and animations of a result."""
