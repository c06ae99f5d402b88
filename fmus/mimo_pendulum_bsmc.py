"""FMU: baseline backstepping sliding-mode controller (BSMC) for the pendulum."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.controllers.mimo_pendulum_control import MimoPendulumBsmc


class MimoPendulumBsmcSlave(BlockSlave):
    block_class = MimoPendulumBsmc
    fmu_name = "mimo_pendulum_bsmc"
