"""FMU: cart-pole inverted pendulum angle dynamics (sensor fault mimo spec)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.plants.mimo_pendulum import MimoPendulumPlant

MimoPendulumPlantSlave = slave_class(MimoPendulumPlant, "mimo_pendulum_plant")
