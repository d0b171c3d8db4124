"""Bridges to the tools our users already use (optional dependencies, imported on use):

* :mod:`slungload_codegen.interop.control` — python-control ``NonlinearIOSystem`` s of the model
  and of a closed loop (``pip install 'slungload-codegen[control]'``).
"""
