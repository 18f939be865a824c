"""wingbeat: design and simulation of flapping-wing micro air vehicles.

SI units and radians everywhere inside; see ``docs/conventions.md``.

Importing ``wingbeat`` (or its ``cases``, ``errors``, ``units`` and ``cli`` modules) does
not import JAX, so ``wingbeat --help`` and ``wingbeat cases`` answer at once; every
subpackage that computes imports :mod:`wingbeat._jaxconfig` first (64-bit JAX).
"""

__version__ = "0.1.0"
