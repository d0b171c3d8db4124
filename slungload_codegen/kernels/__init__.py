"""The kernels and their backends: loading the generated C (ctypes) or NumPy module (:mod:`.loader`),
building and caching the C library (:mod:`.build`), every ctypes call (:mod:`.clib`), and the manifold
and domain checks the kernels and the loops share (:mod:`.validate`)."""

from .loader import Kernels, load_kernels

__all__ = ["Kernels", "load_kernels"]
