"""FMU: AGV prescribed-performance fault-tolerant speed controller."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.controllers.agv_velocity_controller import AgvVelocityController


class AgvVelocityControllerSlave(BlockSlave):
    block_class = AgvVelocityController
    fmu_name = "agv_velocity_controller"
