"""FMU: 4-DOF nonlinear half-car active suspension plant."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.plants.halfcar import HalfCarPlant


class HalfCarPlantSlave(BlockSlave):
    block_class = HalfCarPlant
    fmu_name = "halfcar_plant"
