"""FMU: 3-stage finite-time prescribed-performance adaptive RBF-NN controller (Example 2)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.controllers.hosys_ppf_nn import PpfNnController3

HosysPpfNnController3Slave = slave_class(PpfNnController3, "hosys_ppf_nn_controller3")
