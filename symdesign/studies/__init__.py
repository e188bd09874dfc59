"""The thesis's studies: the four cases, the chapter-3 grid, its claims, the reversal study and the report.

The configurations they start from ship with the package (``symdesign/studies/configs/``).
"""
