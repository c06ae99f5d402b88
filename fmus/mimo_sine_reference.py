"""FMU: sine reference with its first two derivatives."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.sources.mimo_sine_reference import MimoSineReference


class MimoSineReferenceSlave(BlockSlave):
    block_class = MimoSineReference
    fmu_name = "mimo_sine_reference"
