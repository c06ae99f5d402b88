"""FMU: third-order odd-power plant with unmodeled dynamics (high-order dead-zone system, Example 2)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.plants.hosys_plant3 import HighOrderPlant3

HosysPlant3Slave = slave_class(HighOrderPlant3, "hosys_plant3")
