"""What a run leaves: the result, its units sidecar, its file formats, its metrics.

``result`` (:class:`Result`: time and recorded signals with units, run information, summary.json),
``units`` (the ``results.units.json`` sidecar), ``formats`` (Parquet and MATLAB files converted from
results.csv), ``metrics`` (RMS, settling time, violations, ... of recorded signals).
"""
