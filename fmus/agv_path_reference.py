"""FMU: AGV reference path (S-curve / double lane change), projection, path errors and speed plan."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.sources.agv_path_reference import AgvPathReference


class AgvPathReferenceSlave(BlockSlave):
    block_class = AgvPathReference
    fmu_name = "agv_path_reference"
