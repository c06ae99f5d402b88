"""FMU: 3-stage finite-time prescribed-performance adaptive RBF-NN controller (Example 2)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.controllers.hosys_ppf_nn import PpfNnController3


class HosysPpfNnController3Slave(BlockSlave):
    block_class = PpfNnController3
    fmu_name = "hosys_ppf_nn_controller3"
