"""FMU: 4-DOF nonlinear half-car active suspension plant."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.plants.halfcar import HalfCarPlant

HalfcarPlantSlave = slave_class(HalfCarPlant, "halfcar_plant")
