"""What every FMU needs, whichever backend builds it (imports only ``ftc_fmu.core``).

* :mod:`.declaration`: the FMU's declaration (block, model identifier), its variables and value
  references (co-simulation, FMI 3.0's ``time``, the Model Exchange states);
* :mod:`.model_description`, :mod:`.model_description3`, :mod:`.model_description_me`: the
  modelDescription.xml of FMI 2.0, FMI 3.0 and Model Exchange, with :mod:`.description_xml`, what
  they write alike, and :mod:`.units`, the one unit parser (``BaseUnit`` exponents);
* :mod:`.script` (loading a slave script) and :mod:`.registry` (the catalog of ``fmus/``);
* :mod:`.toolchain` (C compiler, MinGW-w64, platform folders), :mod:`.archive` (reproducible zip),
  :mod:`.documentation` (``documentation/index.html``), :mod:`.validation` (FMPy's validator),
  :mod:`.integrity` (every member of an archive readable, every FMI function of its interfaces exported).

The backends that write the FMUs are :mod:`ftc_fmu.backends`.
"""
