"""FMU: third-order odd-power plant with unmodeled dynamics (high-order dead-zone system, Example 2)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.plants.hosys_plant3 import HighOrderPlant3


class HosysPlant3Slave(BlockSlave):
    block_class = HighOrderPlant3
    fmu_name = "hosys_plant3"
