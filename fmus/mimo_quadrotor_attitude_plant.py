"""FMU: quadrotor roll/pitch/yaw dynamics with wind and rotor gyroscopic terms."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.plants.mimo_quadrotor import MimoQuadrotorAttitudePlant

MimoQuadrotorAttitudePlantSlave = slave_class(MimoQuadrotorAttitudePlant, "mimo_quadrotor_attitude_plant")
