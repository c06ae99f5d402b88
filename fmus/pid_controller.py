"""FMU: PID controller with filtered derivative and saturation."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.controllers.pid import PID

PidControllerSlave = slave_class(PID, "pid_controller")
