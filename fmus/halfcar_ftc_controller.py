"""FMU: adaptive finite-time fault-tolerant half-car controller with asymmetric BLFs (enabled = false: passive)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.controllers.halfcar_ftc import HalfCarFtcController

HalfcarFtcControllerSlave = slave_class(HalfCarFtcController, "halfcar_ftc_controller")
