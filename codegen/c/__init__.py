"""The C backend: ``NAME.h`` and ``NAME.c`` (C99), symbols prefixed with the controller's name."""
