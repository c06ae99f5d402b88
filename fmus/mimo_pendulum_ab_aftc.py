"""FMU: adaptive backstepping sensor-fault-tolerant controller (AB-AFTC) for the pendulum."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.controllers.mimo_pendulum_control import MimoPendulumAbAftc

MimoPendulumAbAftcSlave = slave_class(MimoPendulumAbAftc, "mimo_pendulum_ab_aftc")
