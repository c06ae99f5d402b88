"""FMU: residual evaluation on 2 channels (threshold with hysteresis, CUSUM, EWMA; persistence, alarms, isolation)."""

from ftc_fmu.fmi import slave_class
from ftc_fmu.detectors.evaluator import ResidualEvaluator2

ResidualEvaluator2Slave = slave_class(ResidualEvaluator2, "residual_evaluator_2")
