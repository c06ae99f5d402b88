"""FMU: AGV steering controller (PPC-FTC, PPC, CBC-FTC or CBC, selected by the parameter mode)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.controllers.agv_path_controller import AgvPathController


class AgvPathControllerSlave(BlockSlave):
    block_class = AgvPathController
    fmu_name = "agv_path_controller"
