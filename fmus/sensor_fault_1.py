"""FMU: sensor fault injection on 1 channel (bias, drift, loss of accuracy, loss of effectiveness, noise, freeze)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.faults.sensor import SensorFault1


class SensorFault1Slave(BlockSlave):
    block_class = SensorFault1
    fmu_name = "sensor_fault_1"
