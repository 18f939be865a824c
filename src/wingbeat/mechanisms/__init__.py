from wingbeat import _jaxconfig  # noqa: F401  (64-bit JAX before any array is made)
