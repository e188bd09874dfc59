"""Plant models in SymPy: the rigid body with its friction models, and LuGre."""
