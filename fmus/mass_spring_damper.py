"""FMU: the reference mass-spring-damper plant."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.plants.mass_spring_damper import MassSpringDamper


class MassSpringDamperSlave(BlockSlave):
    block_class = MassSpringDamper
    fmu_name = "mass_spring_damper"
