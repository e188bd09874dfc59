"""Robustness sweeps: one controller, many perturbed true plants, a resumable table."""
