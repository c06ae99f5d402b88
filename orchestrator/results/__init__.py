"""What a run leaves: the result, its units sidecar, its file formats, its metrics.

``result`` (:class:`Result`: time and recorded signals with units, run information, summary.json),
``units`` (the ``results.units.json`` sidecar), ``formats`` (Parquet and MATLAB files converted from
results.csv), ``recorded`` (the recorded signals as a metric reads them), ``metrics`` (RMS, settling
time, violations, ... of recorded signals), ``fault_metrics`` (detection delay, false alarms,
isolation, recovery time, ... per fault episode, from the ground-truth labels).
"""
