"""FMU: sensor fault injection on 4 channels (bias, drift, loss of accuracy, loss of effectiveness, noise, freeze)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.faults.sensor import SensorFault4


class SensorFault4Slave(BlockSlave):
    block_class = SensorFault4
    fmu_name = "sensor_fault_4"
