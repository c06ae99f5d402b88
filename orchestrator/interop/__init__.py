"""Other tools' formats and masters: SSP 1.0, FMPy container FMUs, libcosim, and the comparison of
our native and Python FMUs.

``ssp`` (export and import of SSP 1.0 archives), ``container`` (a whole scenario as one FMPy
container FMU), ``libcosim`` (a scenario run under libcosim, the Open Simulation Platform's master),
``compare_backends`` (a scenario run with native and Python FMUs, results.csv compared byte for byte).
"""
