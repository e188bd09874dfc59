"""Imported only by a sweep pool's forkserver (as a preload): it dies with the sweep.

Never import this module in a process that should outlive its parent.
"""

from symdesign.sweep.lifetime import die_with_parent

die_with_parent()
