"""The two ways an FMU is built, and the dispatcher between them.

* :mod:`.python`: the Python FMU (the block's Python code run by our FMI 2.0 binary in the importer's
  Python);
* :mod:`.native`: the native FMU (the block's kernels traced to C with the generic runtime; FMI 2.0
  and 3.0, co-simulation and Model Exchange);
* :mod:`.build`: ``ftc-fmu build``'s dispatcher (which backend, where the FMU goes, up to date).

Both build on :mod:`ftc_fmu.fmu` (declarations, model descriptions, toolchain) and :mod:`ftc_fmu.core`.
"""
