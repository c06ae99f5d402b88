"""FMU: two coupled inverted-pendulum/cart subsystems with cubic springs (high-order dead-zone system, Example 1)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.plants.hosys_coupled_pendulum import CoupledPendulumCartPlant


class HosysCoupledPendulumPlantSlave(BlockSlave):
    block_class = CoupledPendulumCartPlant
    fmu_name = "hosys_coupled_pendulum_plant"
