"""The Python backend: ``NAME.py``, a standard-library-only module with a ``Controller`` class."""
