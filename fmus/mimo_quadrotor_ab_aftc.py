"""FMU: adaptive backstepping sensor-fault-tolerant controller (AB-AFTC) for the quadrotor attitude."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.controllers.mimo_quadrotor_control import MimoQuadrotorAbAftc


class MimoQuadrotorAbAftcSlave(BlockSlave):
    block_class = MimoQuadrotorAbAftc
    fmu_name = "mimo_quadrotor_ab_aftc"
