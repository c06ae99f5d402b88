"""FMU: baseline backstepping sliding-mode controller (BSMC) for the quadrotor attitude."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.controllers.mimo_quadrotor_control import MimoQuadrotorBsmc


class MimoQuadrotorBsmcSlave(BlockSlave):
    block_class = MimoQuadrotorBsmc
    fmu_name = "mimo_quadrotor_bsmc"
