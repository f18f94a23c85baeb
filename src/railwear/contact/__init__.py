"""Contact mechanics: Hertz, Kalker coefficients, creep-force laws, FASTSIM."""
