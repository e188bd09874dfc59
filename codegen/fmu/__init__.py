"""The FMI backend: ``NAME.fmu``, an FMI 2.0 co-simulation FMU built from the C backend's files."""
