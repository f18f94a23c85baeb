"""Wheel and rail cross-section profiles: smooth representations, normals, curvature, standard profiles (S1002, UIC60)."""
