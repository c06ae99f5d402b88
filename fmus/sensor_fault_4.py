"""FMU: sensor fault injection on 4 channels (bias, drift, loss of accuracy, loss of effectiveness, noise, freeze)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.faults.sensor import SensorFault4

SensorFault4Slave = slave_class(SensorFault4, "sensor_fault_4")
