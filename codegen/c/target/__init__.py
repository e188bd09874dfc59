"""The emulated Cortex-M4F target: start-up, linker script, build and run helpers."""
