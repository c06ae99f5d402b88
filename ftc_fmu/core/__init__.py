"""The bottom layer: Block interface, ports, errors, kernels (KernelBlock) with their float runtime
(ops) and tracer (trace, kernel_python, analysis), string formats, integrators, RNG helpers."""

from .block import Block
from .diagram import BlockDiagram
from .schedule import AlgebraicLoopError, gauss_seidel_schedule
from .errors import (BlockDefinitionError, FtcFmuError, InputValueError, ParameterError,
                     UnknownNameError)
from .integrators import RK4, AdaptiveIVP, make_integrator, rk4_ops, rk4_step
from .ports import Experiment, Input, Output, Parameter, State
from .rng import make_rng

__all__ = ["Block", "BlockDiagram", "AlgebraicLoopError", "Parameter", "Input", "Output", "State", "Experiment", "RK4", "AdaptiveIVP",
           "make_integrator", "rk4_step", "rk4_ops", "make_rng", "FtcFmuError", "ParameterError",
           "InputValueError", "UnknownNameError", "BlockDefinitionError"]
