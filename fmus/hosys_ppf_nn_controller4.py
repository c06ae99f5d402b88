"""FMU: 4-stage finite-time prescribed-performance adaptive RBF-NN controller (Example 1, one per subsystem)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.controllers.hosys_ppf_nn import PpfNnController4

HosysPpfNnController4Slave = slave_class(PpfNnController4, "hosys_ppf_nn_controller4")
