"""The native FMU: the block's kernels traced to C, compiled with the generic runtime.

* :mod:`.codegen`: the C model of a block (``model.h``, ``model.c``: variable table, defaults,
  kernels), written with :mod:`.emit_c` (a traced kernel as a C function);
* :mod:`.build`: sources, compilation (this platform and Windows with MinGW-w64) and archive;
* ``runtime/``: the generic C runtime every native FMU compiles (FMI 2.0 and 3.0 API layers,
  instance, formats, strings, random numbers, Model Exchange).
"""
