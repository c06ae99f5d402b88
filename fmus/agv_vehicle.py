"""FMU: planar single-track vehicle of the AGV path-following system (world coordinates)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.plants.agv_vehicle import AgvVehicle


class AgvVehicleSlave(BlockSlave):
    block_class = AgvVehicle
    fmu_name = "agv_vehicle"
