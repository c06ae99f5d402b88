"""FMU: discrete Luenberger observer of an LTI model given as parameters, with the residual y - y_hat."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.detectors.observer import ObserverResidual

ObserverResidualSlave = slave_class(ObserverResidual, "observer_residual")
