"""ribbon-repro: the claims of Xin & Davidovitch (Part II) checked against two independent solvers.

Modules: ``scenes`` (named scene sets), ``claims`` (the registry), ``observables``, ``fit``,
``verdict`` (the rule), ``results`` (tables on disk), ``run`` (the runner), ``report``, ``cli``.
"""

__all__ = ["__version__"]
__version__ = "0.1.0"
