"""Wear-evolving surfaces: periodic radius functions (B-spline, trigonometric) evaluable in numba kernels."""
