"""FMU: the reference mass-spring-damper plant."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.plants.mass_spring_damper import MassSpringDamper

MassSpringDamperSlave = slave_class(MassSpringDamper, "mass_spring_damper")
