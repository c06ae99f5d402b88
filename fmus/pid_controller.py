"""FMU: PID controller with filtered derivative and saturation."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.controllers.pid import PID


class PidControllerSlave(BlockSlave):
    block_class = PID
    fmu_name = "pid_controller"
