"""ftc-fmu: fault-tolerant-control research systems as FMI 2.0 and 3.0 FMUs (native C or Python).

Layers (imports go down only; ``tests/test_architecture.py`` checks it)::

    ftc_fmu.cli, orchestrator.cli                   the command line
    orchestrator/                                   co-simulation of FMUs: masters, scenarios, results
    ftc_fmu.backends.{python,native}, .build        writing FMUs: Python FMU, native C FMU, dispatcher
    ftc_fmu.fmi                                     public re-export for slave scripts (slave_class)
    ftc_fmu.fmu                                     what every FMU needs: declaration, model descriptions
    ftc_fmu.{plants,controllers,faults,sources}     model blocks, knowing only core
    ftc_fmu.core                                    Block, ports, kernels and their float runtime, tracer

``fmus/`` holds one slave script per FMU.
"""

__version__ = "0.1.0"
