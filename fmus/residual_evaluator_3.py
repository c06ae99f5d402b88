"""FMU: residual evaluation on 3 channels (threshold with hysteresis, CUSUM, EWMA; persistence, alarms, isolation)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.detectors.evaluator import ResidualEvaluator3

ResidualEvaluator3Slave = slave_class(ResidualEvaluator3, "residual_evaluator_3")
