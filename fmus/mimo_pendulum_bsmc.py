"""FMU: baseline backstepping sliding-mode controller (BSMC) for the pendulum."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.controllers.mimo_pendulum_control import MimoPendulumBsmc

MimoPendulumBsmcSlave = slave_class(MimoPendulumBsmc, "mimo_pendulum_bsmc")
