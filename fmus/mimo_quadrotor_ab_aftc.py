"""FMU: adaptive backstepping sensor-fault-tolerant controller (AB-AFTC) for the quadrotor attitude."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.controllers.mimo_quadrotor_control import MimoQuadrotorAbAftc

MimoQuadrotorAbAftcSlave = slave_class(MimoQuadrotorAbAftc, "mimo_quadrotor_ab_aftc")
