"""FMU: AGV prescribed-performance fault-tolerant speed controller."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.controllers.agv_velocity_controller import AgvVelocityController

AgvVelocityControllerSlave = slave_class(AgvVelocityController, "agv_velocity_controller")
