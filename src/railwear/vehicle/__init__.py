"""The rail vehicle (third model): wheelsets in bogie frames under a car body.

``config.py`` its run configuration, ``model.py``
the model behind the contract (its compiled right-hand side is
``railwear.models.vehicle_kernel``, beside the other kernels, so that ``models`` does not
need this package), ``reference.py`` its plain-numpy twin, ``simulate.py`` time runs,
``curving.py`` steady curving, ``analysis.py`` the critical mode and the hunting sweep,
``analysis_adapter.py`` what the shared analysis commands of ``railwear.analysis.commands`` need
of the vehicle, ``commands.py`` the ``railwear vehicle`` group.
"""
