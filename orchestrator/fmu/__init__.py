"""The FMUs the orchestrator runs: their description, status codes, one adapter per FMI version
and interface, and their archives.

``description`` (:class:`FmuDescription`: the checked modelDescription of an FMI 2.0 or 3.0 FMU,
co-simulation or Model Exchange, and the interface run), ``status`` (FMI status codes, the untyped
C calls the hot loop makes), ``component`` (an FMI 2.0 co-simulation instance), ``component_fmi3``
(an FMI 3.0 co-simulation instance), ``model_exchange`` (FMI 2.0/3.0 Model Exchange instances
integrated by the orchestrator), ``interfaces`` (which component class runs a description),
``archives`` (safe extraction of FMU and SSP zip archives), ``binary`` (the FMU's binary exports every
FMI function of the interface run, checked before FMPy loads it), ``optional_inputs`` (the inputs an
FMU marks optional with an ftc-fmu tool annotation: run unconnected without a warning).
"""
