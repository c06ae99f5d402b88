"""Discrete Luenberger observer of an LTI model given as parameters; its output residual ``y - y_hat``.

The model (discrete time, at the block's communication step ``h``; the discretisation is the
user's, see :mod:`ftc_fmu.detectors.discretisation` for the exact discrete model of a plant that
integrates with RK4)::

    y_hat_k     = C x_hat_k + D u_k
    r_k         = y_k - y_hat_k                                   (the residual, output)
    x_hat_{k+1} = A x_hat_k + B u_k + L r_k                       (= A x + B u + L (y - C x - D u))

from ``x_hat_0 = x_hat0``. ``A`` (n x n), ``B`` (n x m), ``C`` (p x n), ``D`` (p x m), ``L`` (n x p)
and ``x_hat0`` (n numbers) are String parameters in the NumberRows format (``"a11 a12; a21 a22"``:
numbers separated by spaces or commas, rows by ``;``). Sizes: ``n <= 8`` states
(:data:`MAX_STATES`), ``m <= 4`` inputs ``u_1..u_4`` and ``p <= 4`` outputs ``y_1..y_4``
(:data:`MAX_INPUTS`, :data:`MAX_OUTPUTS`); the model's ``n``, ``m`` and ``p`` are the sizes of ``A``,
``B`` (columns) and ``C`` (rows). Inputs beyond ``m`` and measurements beyond ``p`` are not read;
outputs beyond ``p`` (``r_j``, ``y_hat_j``) and beyond ``n`` (``x_hat_i``) are 0. ``D = "0"`` and
``x_hat0 = "0"`` stand for zeros of any size.

Checks: each matrix's text, its size limits and ``A`` square at set time (each parameter alone);
the shapes against each other (``B`` has n rows, ``C`` n columns, ``D`` p x m, ``L`` n x p,
``x_hat0`` n numbers) when the block is reset (FMU: at ``exitInitializationMode``, since an
importer may set the parameters in any order), each refusal naming the parameter, its shape and
the expected one.

Operation order (both backends): every matrix-vector product is a left-to-right sum over all
:data:`MAX_STATES` (or :data:`MAX_INPUTS`, :data:`MAX_OUTPUTS`) columns, the cells outside the
matrix being 0; ``A x_hat + B u`` is summed first, then ``L r`` is added.
"""

from __future__ import annotations

from typing import Any, Sequence

from ..core import Experiment, Input, Output, Parameter, State
from ..core.formats import NumberRows
from ..core.kernels import KernelBlock

#: Largest state dimension n.
MAX_STATES = 8
#: Largest number of model inputs m (ports u_1..u_4).
MAX_INPUTS = 4
#: Largest number of model outputs p (ports y_1..y_4, r_1..r_4, y_hat_1..y_hat_4).
MAX_OUTPUTS = 4
#: Longest matrix text (characters): 64 numbers of 17 significant digits fit.
MAX_TEXT = 4096


def _check_square(ops, a) -> None:
    ops.require(a.columns == a.rows, "that is square (n x n): it has {:g} rows of {:g} numbers", a.rows, a.columns)


A_FORMAT = NumberRows(f"a square state matrix 'a11 a12; a21 a22' of at most {MAX_STATES} states",
                      max_rows=MAX_STATES, max_columns=MAX_STATES, max_length=MAX_TEXT, check=_check_square)
B_FORMAT = NumberRows(f"an input matrix 'b11 b12; b21 b22': one row per state, one column per input (at most "
                      f"{MAX_INPUTS})", max_rows=MAX_STATES, max_columns=MAX_INPUTS, max_length=MAX_TEXT)
C_FORMAT = NumberRows(f"an output matrix 'c11 c12; c21 c22': one row per output (at most {MAX_OUTPUTS}), one column "
                      f"per state", max_rows=MAX_OUTPUTS, max_columns=MAX_STATES, max_length=MAX_TEXT)
D_FORMAT = NumberRows(f"a feedthrough matrix 'd11 d12; d21 d22': one row per output, one column per input, or 0",
                      max_rows=MAX_OUTPUTS, max_columns=MAX_INPUTS, max_length=MAX_TEXT)
L_FORMAT = NumberRows(f"an observer gain 'l11 l12; l21 l22': one row per state, one column per output (at most "
                      f"{MAX_OUTPUTS})", max_rows=MAX_STATES, max_columns=MAX_OUTPUTS, max_length=MAX_TEXT)
X0_FORMAT = NumberRows(f"one row of initial state estimates 'x1 x2 ...' (at most {MAX_STATES}), or 0",
                       max_rows=1, max_columns=MAX_STATES, max_length=MAX_TEXT)


def _shape(numbers) -> tuple:
    return numbers.rows, numbers.columns


class ObserverResidual(KernelBlock):
    """Discrete Luenberger observer with residual output (see :mod:`ftc_fmu.detectors.observer`)."""

    description = (f"Discrete Luenberger observer x_hat[k+1] = A x_hat + B u + L (y - C x_hat - D u) of an LTI model "
                   f"given as parameters (n <= {MAX_STATES} states, m <= {MAX_INPUTS} inputs, p <= {MAX_OUTPUTS} "
                   f"outputs); outputs the residual r = y - y_hat, the output estimate y_hat and the state estimate "
                   f"x_hat. r and y_hat read the inputs directly.")
    parameters = (
        Parameter("A", "1 0.001; -0.004 0.9996", "", "state matrix A (n x n, discrete time at the communication step); "
                  "default: a mass-spring-damper at 1 ms (Euler)", format=A_FORMAT),
        Parameter("B", "0; 0.001", "", "input matrix B (n x m)", format=B_FORMAT),
        Parameter("C", "1 0", "", "output matrix C (p x n)", format=C_FORMAT),
        Parameter("D", "0", "", "feedthrough matrix D (p x m); 0: none", format=D_FORMAT),
        Parameter("L", "0.1; 2", "", "observer gain L (n x p); the error dynamics are A - L C", format=L_FORMAT),
        Parameter("x_hat0", "1 0", "", "initial state estimate (n numbers in a row); 0: zeros", format=X0_FORMAT),
    )
    inputs = (*(Input(f"u_{q}", 0.0, "", f"model input {q} (e.g. the command to the actuator)")
                for q in range(1, MAX_INPUTS + 1)),
              *(Input(f"y_{j}", 0.0, "", f"measured output {j}") for j in range(1, MAX_OUTPUTS + 1)))
    outputs = (*(Output(f"r_{j}", "", f"residual y_{j} - y_hat_{j} (0 beyond the model's outputs)",
                        depends_on=(f"y_{j}", *(f"u_{q}" for q in range(1, MAX_INPUTS + 1))))
                 for j in range(1, MAX_OUTPUTS + 1)),
               *(Output(f"y_hat_{j}", "", f"output estimate (C x_hat + D u)_{j} (0 beyond the model's outputs)",
                        depends_on=tuple(f"u_{q}" for q in range(1, MAX_INPUTS + 1)))
                 for j in range(1, MAX_OUTPUTS + 1)),
               *(Output(f"x_hat_{i}", "", f"state estimate {i} (0 beyond the model's states)")
                 for i in range(1, MAX_STATES + 1)))
    states = (State("x_hat", "", "the state estimate (kernel states x_hat_state_1 ... x_hat_state_8)"),)
    kernel_states = tuple(f"x_hat_state_{i}" for i in range(1, MAX_STATES + 1))
    default_experiment = Experiment(0.0, 10.0, 1e-3)

    # ------------------------------------------------------------------ checks
    def kernel_check(self, ops) -> None:
        a, b, c, d, l, x0 = (ops.numbers(v) for v in (self.A, self.B, self.C, self.D, self.L, self.x_hat0))
        n, m, p = a.rows, b.columns, c.rows
        ops.require(b.rows == n, "parameter B is {:g} x {:g}; expected n = {:g} rows (one per state of A) and one "
                                 "column per input", *_shape(b), n)
        ops.require(c.columns == n, "parameter C is {:g} x {:g}; expected one row per output and n = {:g} columns "
                                    "(one per state of A)", *_shape(c), n)
        d_zero = ops.logical_and(ops.logical_and(d.rows == 1, d.columns == 1), d.cell(0, 0) == 0.0)
        ops.require(ops.logical_or(d_zero, ops.logical_and(d.rows == p, d.columns == m)),
                    "parameter D is {:g} x {:g}; expected p x m = {:g} x {:g} (the rows of C by the columns of B), "
                    "or 0 for no feedthrough", *_shape(d), p, m)
        ops.require(ops.logical_and(l.rows == n, l.columns == p),
                    "parameter L is {:g} x {:g}; expected n x p = {:g} x {:g} (the states of A by the rows of C)",
                    *_shape(l), n, p)
        x0_zero = ops.logical_and(x0.columns == 1, x0.cell(0, 0) == 0.0)
        ops.require(ops.logical_or(x0_zero, x0.columns == n),
                    "parameter x_hat0 has {:g} numbers; expected n = {:g} (one per state of A), or 0", x0.columns, n)

    # ------------------------------------------------------------------ kernels
    def kernel_init(self, ops) -> None:
        x0 = ops.numbers(self.x_hat0)
        for i in range(MAX_STATES):
            setattr(self, f"x_hat_state_{i + 1}", x0.cell(0, i))

    def _estimate(self) -> Sequence[Any]:
        return tuple(getattr(self, f"x_hat_state_{i}") for i in range(1, MAX_STATES + 1))

    def _inputs(self) -> Sequence[Any]:
        return tuple(getattr(self, f"u_{q}") for q in range(1, MAX_INPUTS + 1))

    @staticmethod
    def _row_times(numbers, row: int, values: Sequence[Any]):
        """``sum_j numbers[row, j] values[j]``, left to right over every column of ``values``."""
        total = numbers.cell(row, 0) * values[0]
        for j in range(1, len(values)):
            total = total + numbers.cell(row, j) * values[j]
        return total

    def _residuals(self, ops):
        """``(y_hat_j, r_j)`` for every output port ``j`` (0 beyond the model's outputs)."""
        c, d = ops.numbers(self.C), ops.numbers(self.D)
        x, u = self._estimate(), self._inputs()
        p = c.rows
        estimates, residuals = [], []
        for j in range(MAX_OUTPUTS):
            y_hat = self._row_times(c, j, x) + self._row_times(d, j, u)
            in_model = j < p
            estimates.append(ops.where(in_model, y_hat, 0.0))
            residuals.append(ops.where(in_model, getattr(self, f"y_{j + 1}") - y_hat, 0.0))
        return estimates, residuals

    def kernel_outputs(self, ops) -> None:
        estimates, residuals = self._residuals(ops)
        for j in range(MAX_OUTPUTS):
            setattr(self, f"y_hat_{j + 1}", estimates[j])
            setattr(self, f"r_{j + 1}", residuals[j])
        for i in range(1, MAX_STATES + 1):
            setattr(self, f"x_hat_{i}", getattr(self, f"x_hat_state_{i}"))

    def kernel_advance(self, ops, t: float, h: float) -> None:
        a, b, l = ops.numbers(self.A), ops.numbers(self.B), ops.numbers(self.L)
        _, residuals = self._residuals(ops)
        x, u = self._estimate(), self._inputs()
        n = a.rows
        following = [ops.where(i < n, (self._row_times(a, i, x) + self._row_times(b, i, u))
                               + self._row_times(l, i, residuals), 0.0)
                     for i in range(MAX_STATES)]
        for i in range(MAX_STATES):
            setattr(self, f"x_hat_state_{i + 1}", following[i])
