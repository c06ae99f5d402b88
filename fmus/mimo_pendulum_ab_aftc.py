"""FMU: adaptive backstepping sensor-fault-tolerant controller (AB-AFTC) for the pendulum."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.controllers.mimo_pendulum_control import MimoPendulumAbAftc


class MimoPendulumAbAftcSlave(BlockSlave):
    block_class = MimoPendulumAbAftc
    fmu_name = "mimo_pendulum_ab_aftc"
