"""Wear: wear laws (power/energy -> material loss) and wear collection (mapping dissipated energy to the surface)."""
