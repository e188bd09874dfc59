"""Verification: the symbolic design against the numeric twin, and generated code against the twin's law."""
