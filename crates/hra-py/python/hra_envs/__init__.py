"""hra's environments and HRA's advantage math for Python.

- :func:`advantages`: multi-horizon GAE and the HRA combiners of ``hra advantages``
  (hra-core's case schema), returning NumPy arrays.

Bad arguments raise ``ValueError`` whose message starts with the argument's name.
"""

from ._advantages import advantages

__all__ = ["advantages"]

