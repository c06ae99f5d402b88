"""FMU: baseline backstepping sliding-mode controller (BSMC) for the quadrotor attitude."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.controllers.mimo_quadrotor_control import MimoQuadrotorBsmc

MimoQuadrotorBsmcSlave = slave_class(MimoQuadrotorBsmc, "mimo_quadrotor_bsmc")
