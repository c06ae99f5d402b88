"""FMU: residual evaluation on 1 channel (threshold with hysteresis, CUSUM, EWMA; persistence, alarms, isolation)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.detectors.evaluator import ResidualEvaluator1

ResidualEvaluator1Slave = slave_class(ResidualEvaluator1, "residual_evaluator_1")
