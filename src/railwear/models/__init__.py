"""Dynamical models (the fast time scale): parameters, state layout, initial state, numba right-hand sides."""
