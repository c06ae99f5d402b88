"""FMU: planar single-track vehicle of the AGV path-following system (world coordinates)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.plants.agv_vehicle import AgvVehicle

AgvVehicleSlave = slave_class(AgvVehicle, "agv_vehicle")
