"""ricl.ocp: CasADi symbolic models and optimal-control ground truth.

Submodules are imported on demand (``import ocp.riccati``); this package imports
nothing heavy itself.
"""
