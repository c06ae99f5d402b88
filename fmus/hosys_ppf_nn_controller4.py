"""FMU: 4-stage finite-time prescribed-performance adaptive RBF-NN controller (Example 1, one per subsystem)."""

from ftc_fmu.fmi import BlockSlave
from ftc_fmu.controllers.hosys_ppf_nn import PpfNnController4


class HosysPpfNnController4Slave(BlockSlave):
    block_class = PpfNnController4
    fmu_name = "hosys_ppf_nn_controller4"
