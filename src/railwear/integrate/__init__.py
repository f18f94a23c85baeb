"""Integrators: inner (fast time, compiled Runge-Kutta) and outer (slow time, geometry update schemes)."""
