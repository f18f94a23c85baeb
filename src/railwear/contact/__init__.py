"""Contact mechanics: Hertz, Kalker coefficients, creep-force laws, FASTSIM.

Main entry points (see docs/contact.md):

- :func:`railwear.contact.hertz.hertz_contact` and the numba ``hertz_kernel``
- :func:`railwear.contact.kalker.kalker_coefficients` and ``kalker_coefficients_kernel``
- :func:`railwear.contact.creep_laws.get_law` -> a :class:`~railwear.contact.creep_laws.CreepForceLaw`;
  numba kernels ``kalker_linear_kernel``, ``vermeulen_johnson_kernel``,
  ``shen_hedrick_elkins_kernel``, ``polach_kernel``
- :func:`railwear.contact.fastsim.fastsim` and ``fastsim_forces_kernel``
"""
