"""The wheelset on real profiles: the second dynamical model (paper sec. 2.1, Fig. 3).

``model`` (``WheelsetModel``, tables, tracks), ``config`` (the run config and its
sections), ``simulate`` (time simulation through the compiled inner integrator),
``reference`` (the plain-numpy equations for the conformance suite), ``figures``,
``analysis_adapter`` (what the shared analysis commands of ``railwear.analysis.commands`` need
of the wheelset) and ``commands`` (the ``railwear wheelset`` group). Its compiled right-hand side is
``railwear.models.wheelset_kernel``; this package sits above ``models``, ``geometry``,
``io`` and ``integrate``, which it combines.
"""
