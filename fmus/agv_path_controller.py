"""FMU: AGV steering controller (PPC-FTC, PPC, CBC-FTC or CBC, selected by the parameter mode)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.controllers.agv_path_controller import AgvPathController

AgvPathControllerSlave = slave_class(AgvPathController, "agv_path_controller")
