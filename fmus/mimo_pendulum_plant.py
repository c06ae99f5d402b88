"""FMU: cart-pole inverted pendulum angle dynamics (sensor fault mimo spec)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.plants.mimo_pendulum import MimoPendulumPlant


class MimoPendulumPlantSlave(BlockSlave):
    block_class = MimoPendulumPlant
    fmu_name = "mimo_pendulum_plant"
