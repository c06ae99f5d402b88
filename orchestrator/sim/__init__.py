"""Co-simulation: the system description, scenario files, the masters and their step loop, the
recorder, running a system, and output folders.

``system`` (:class:`System`: components, connections, experiment, validation), ``scenario`` (TOML
scenario files; :func:`run_scenario`), ``master`` (Gauss-Seidel and Jacobi fixed-step masters),
``stepper`` + ``stepper.c`` (the master's compiled step loop), ``recorder`` (rows streamed to CSV with
bounded memory), ``run`` (running a validated system, in memory or into an output folder),
``output_folder`` (output folders checked before a run and locked during it).
"""
