"""FMU: AGV reference path (S-curve / double lane change), projection, path errors and speed plan."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.sources.agv_path_reference import AgvPathReference

AgvPathReferenceSlave = slave_class(AgvPathReference, "agv_path_reference")
