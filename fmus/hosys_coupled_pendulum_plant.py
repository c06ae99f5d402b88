"""FMU: two coupled inverted-pendulum/cart subsystems with cubic springs (high-order dead-zone system, Example 1)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.plants.hosys_coupled_pendulum import CoupledPendulumCartPlant

HosysCoupledPendulumPlantSlave = slave_class(CoupledPendulumCartPlant, "hosys_coupled_pendulum_plant")
