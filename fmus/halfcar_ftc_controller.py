"""FMU: adaptive finite-time fault-tolerant half-car controller with asymmetric BLFs (enabled = false: passive)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.controllers.halfcar_ftc import HalfCarFtcController


class HalfCarFtcControllerSlave(BlockSlave):
    block_class = HalfCarFtcController
    fmu_name = "halfcar_ftc_controller"
