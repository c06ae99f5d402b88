"""FMU: quadrotor roll/pitch/yaw dynamics with wind and rotor gyroscopic terms."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.plants.mimo_quadrotor import MimoQuadrotorAttitudePlant


class MimoQuadrotorAttitudePlantSlave(BlockSlave):
    block_class = MimoQuadrotorAttitudePlant
    fmu_name = "mimo_quadrotor_attitude_plant"
