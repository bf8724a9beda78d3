"""mpgrammar: PCFGs induced by MCMC for sequencing movement primitives on a simulated 7-DoF arm.

This package holds only what every other package shares and may import without breaking their
purity: the base of every user-facing error (:mod:`mpgrammar.errors`). The work is in
``grammar``, ``primitives``, ``envs``, ``agents`` and ``experiments``.
"""

__version__ = "0.1.0"
