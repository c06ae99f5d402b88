"""ftc-fmu: fault-tolerant-control research systems as FMI 2.0 co-simulation FMUs.

Layers (imports go down only)::

    ftc_fmu.cli           command line
    orchestrator/         co-simulation master (FMPy), scenarios, recording
    fmus/                 one slave script per FMU
    ftc_fmu.fmi           pythonfmu authoring layer
    ftc_fmu.{plants,controllers,faults,sources}   pure numpy blocks
    ftc_fmu.core          Block interface, ports, integrators, RNG helpers
"""

__version__ = "0.1.0"
