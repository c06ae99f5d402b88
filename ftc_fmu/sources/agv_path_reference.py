"""Path reference of the AGV tests: projection of the vehicle onto the path, path errors and speed plan.

Spec §3 and §6.2. The path (S-curve or double lane change, :mod:`ftc_fmu.sources.agv_paths`) is
sampled by arc length. At each communication point the vehicle CG ``p = (x, y)`` is projected onto
the path:

1. the nearest sample ``i`` is found by descending the distance from the previous point's sample,
   within a window of ``-search_back`` / ``+search_ahead`` metres of arc around it (the distance
   is unimodal in that window for any path whose radius of curvature exceeds the lateral offset,
   so this finds the window's nearest sample);
2. ``s = s_i + (p - p_i).t_i`` and ``e_d = (p - p_i).n_i`` with the sample's unit tangent ``t_i``
   and left normal ``n_i = (-sin psi_i, cos psi_i)``;
3. psi_s, kappa and dkappa/ds are interpolated linearly in ``s``.

Outputs: ``e_psi = wrap(psi - psi_s(s))``, ``v_s = vx / (1 - e_d kappa)``, the desired speed
``v_d(s)`` and its rate ``dv_d/dt(s)``, and the foot point ``(x_ref, y_ref)`` of the projection
with the path heading ``psi_ref``. Every output is a direct-feedthrough function of the inputs;
the only state is the index of the last projection, which advances in :meth:`kernel_advance`.

The math is written as kernels (:class:`~ftc_fmu.core.kernels.KernelBlock`). The kernels index the
path table of the block's maneuver with ``ops.index``: a Python block holds the table built from its
own geometry parameters; the native FMU holds the tables of the default geometries as constants
and refuses other geometry parameters (:attr:`AgvPathReference.native_options`).
"""

from __future__ import annotations

import math
from typing import Any, Callable, ClassVar, Dict, Optional, Sequence, Tuple

from ..core import Experiment, Input, Output, Parameter, State
from ..core.kernels import KernelBlock
from ..core.ops import FLOAT_OPS
from .agv_paths import PathTable, dlc_path, scurve_path, scurve_speed_plan

MANEUVERS = {0: "S-curve (clothoid bends, variable speed)", 1: "double lane change (constant speed)"}
_XY = ("x", "y")


#: The parameters that define the path geometry of each maneuver (in the order its builder takes them).
GEOMETRY = {0: ("s_half_length", "s_kappa_max", "s_leadout", "ds"),
            1: ("dlc_stretch", "dlc_dy1", "dlc_dy2", "dlc_dx1", "dlc_dx2", "dlc_xs1", "dlc_xs2", "dlc_x_end", "ds")}
#: Steps of the nearest-sample descent written out before a loop over the rest of the window takes
#: over: the vehicle crosses at most one sample (ds = 5 cm) per communication step in the usual runs.
UNROLLED_MOVES = 2


def wrap_angle(angle: Any) -> Any:
    """``angle`` wrapped into [-pi, pi) (rad); plain arithmetic, so it works on traced values too."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def path_of(maneuver: int, value: Callable[[str], float]) -> PathTable:
    """The path table of ``maneuver`` (0 S-curve, 1 double lane change), ``value(name)`` giving each
    geometry parameter of :data:`GEOMETRY`."""
    builder = scurve_path if maneuver == 0 else dlc_path
    return builder(*(float(value(name)) for name in GEOMETRY[maneuver]))


def default_path_tables(parameters: Sequence[Parameter]) -> Tuple[Tuple[int, PathTable], ...]:
    """``((maneuver, path table), ...)`` of every maneuver at the default values of ``parameters``."""
    defaults = {p.name: p.default for p in parameters}
    return tuple((maneuver, path_of(maneuver, defaults.__getitem__)) for maneuver in GEOMETRY)


def floor_divide(ops: Any, a: Any, b: Any) -> Any:
    """Python's float ``a // b`` from ``%`` and ``floor`` (CPython's rounding of the quotient of
    ``a - a % b``; the same integer as CPython's ``a // b`` for quotients far below 2**52)."""
    quotient = (a - a % b) / b
    whole = ops.floor(quotient)
    return ops.where(quotient - whole > 0.5, whole + 1.0, whole)


def _descend(ops: Any, distance: Callable[[Any], Any], i: Any, best: Any, bound: Any, forward: bool,
             budget: Any, unmoved: Optional[Callable[[], Any]] = None) -> Any:
    """Move from sample ``i`` (squared distance ``best``) one sample at a time towards ``bound``
    while the squared distance decreases, at most ``budget`` moves; returns the end sample, or
    ``unmoved()`` if the first move is not made (default: ``i``). The first moves are nested
    branches (each runs only if the previous one moved, and reads no sample outside the window),
    the rest a loop."""

    def loop(i: Any, best: Any) -> Any:
        def body(j: Any, i: Any, best: Any, going: Any) -> Tuple[Any, Any, Any]:
            def step() -> Tuple[Any, Any, Any]:
                inside = i < bound if forward else i > bound
                candidate = ops.where(inside, i + 1 if forward else i - 1, i)  # stays inside the table
                d = distance(candidate)
                move = ops.logical_and(inside, ops.logical_not(d >= best))
                return ops.where(move, candidate, i), ops.where(move, d, best), move

            return ops.cond(going, step, lambda: (i, best, going))

        return ops.fold(budget - UNROLLED_MOVES, body, (i, best, True))[0]

    def after(moves: int, i: Any, best: Any) -> Any:
        if moves == UNROLLED_MOVES:
            return loop(i, best)
        stay = unmoved if moves == 0 and unmoved is not None else (lambda: i)

        def neighbour() -> Any:
            candidate = i + 1 if forward else i - 1
            d = distance(candidate)
            return ops.cond(d >= best, stay, lambda: after(moves + 1, candidate, d))

        return ops.cond(i < bound if forward else i > bound, neighbour, stay)

    return after(0, i, best)


def nearest_sample(ops: Any, path: PathTable, x: Any, y: Any, start: Any, back: Any, ahead: Any) -> Any:
    """Index of the path sample nearest to (x, y) found by descent from ``start``.

    The search moves one sample at a time while the squared distance decreases, forward first and
    backward only if it did not move forward, staying within ``[start - back, start + ahead]`` and
    the table. A kernel helper: ``ops`` first (:data:`~ftc_fmu.core.kernels.FLOAT_OPS` for floats).
    """
    xs, ys = path.x, path.y

    def distance(k: Any) -> Any:
        dx = x - ops.index(xs, k)
        dy = y - ops.index(ys, k)
        return dx * dx + dy * dy

    last = path.count - 1
    highest = start + ahead
    hi = ops.where(highest < last, highest, last)
    i = ops.where(start < hi, start, hi)
    best = distance(i)

    def backward() -> Any:
        lowest = start - back
        return _descend(ops, distance, i, best, ops.where(lowest > 0, lowest, 0), False, back)

    return _descend(ops, distance, i, best, hi, True, ahead, unmoved=backward)


class AgvPathReference(KernelBlock):
    """Reference path, projection of the vehicle onto it, path-following errors and speed plan (spec §3, §6.2)."""

    description = ("AGV path reference: projects the vehicle CG onto the S-curve or double-lane-change "
                   "path sampled by arc length and outputs the arc length, lateral offset e_d (left "
                   "positive), heading error, curvature and its slope, path speed v_s, the desired speed "
                   "plan v_d(s) and the reference point. All outputs read the vehicle pose directly.")
    parameters = (
        Parameter("maneuver", 0, "", "path: 0 S-curve (spec §3.1), 1 double lane change (spec §3.2)",
                  kind=int, choices=(0, 1)),
        Parameter("v_d0", 60.0 / 3.6, "m/s", "desired speed at s = 0 (S-curve plan) or constant desired speed (DLC)",
                  min=0.1, max=100.0),
        Parameter("s_half_length", 250.0, "m", "S-curve: half length l (each bend is l long)", min=1.0, max=1e5),
        Parameter("s_kappa_max", 0.01, "1/m", "S-curve: peak curvature of the bends", min=0.0, max=1.0),
        Parameter("s_alpha", 0.02, "1/s2", "S-curve: slope alpha_s of the desired-acceleration plan, eq. (53)",
                  min=0.0, max=10.0),
        Parameter("s_leadout", 700.0, "m", "S-curve: length of the straight after the bends", min=0.0, max=1e5),
        Parameter("dlc_stretch", 1.5, "", "DLC: longitudinal stretch of the standard path", min=0.1, max=100.0),
        Parameter("dlc_dy1", 4.05, "m", "DLC: first lateral shift", min=-100.0, max=100.0),
        Parameter("dlc_dy2", 5.7, "m", "DLC: second lateral shift", min=-100.0, max=100.0),
        Parameter("dlc_dx1", 25.0, "m", "DLC: length of the first transition (before stretching)", min=0.1, max=1e4),
        Parameter("dlc_dx2", 21.95, "m", "DLC: length of the second transition (before stretching)", min=0.1, max=1e4),
        Parameter("dlc_xs1", 27.19, "m", "DLC: X of the first transition (before stretching)", min=-1e4, max=1e4),
        Parameter("dlc_xs2", 56.46, "m", "DLC: X of the second transition (before stretching)", min=-1e4, max=1e4),
        Parameter("dlc_x_end", 450.0, "m", "DLC: path end along X", min=1.0, max=1e5),
        Parameter("ds", 0.05, "m", "arc-length spacing of the path samples", min=1e-3, max=10.0),
        Parameter("search_back", 20.0, "m", "projection window behind the previous projection", min=0.0, max=1e4),
        Parameter("search_ahead", 40.0, "m", "projection window ahead of the previous projection", min=0.0, max=1e4),
    )
    inputs = (
        Input("x", 0.0, "m", "world X of the vehicle CG"),
        Input("y", 0.0, "m", "world Y of the vehicle CG"),
        Input("psi", 0.0, "rad", "vehicle yaw angle"),
        Input("vx", 0.0, "m/s", "vehicle forward speed"),
    )
    outputs = (
        Output("s_path", "m", "arc length of the projection point", depends_on=_XY),
        Output("e_d", "m", "lateral offset of the CG from the path, left positive", depends_on=_XY),
        Output("e_psi", "rad", "heading error wrap(psi - psi_s)", depends_on=("x", "y", "psi")),
        Output("kappa", "1/m", "path curvature at the projection (left positive)", depends_on=_XY),
        Output("dkappa_ds", "1/m2", "arc-length derivative of the curvature", depends_on=_XY),
        Output("v_s", "m/s", "path speed vx / (1 - e_d kappa)", depends_on=("x", "y", "vx")),
        Output("v_d", "m/s", "desired speed v_d(s)", depends_on=_XY),
        Output("v_d_dot", "m/s2", "desired acceleration dv_d/dt at s, eq. (53)", depends_on=_XY),
        Output("x_ref", "m", "world X of the projection (foot) point", depends_on=_XY),
        Output("y_ref", "m", "world Y of the projection (foot) point", depends_on=_XY),
        Output("psi_ref", "rad", "path heading psi_s at the projection, unwrapped", depends_on=_XY),
    )
    states = (State("last_index", "", "path sample nearest to the vehicle at the previous communication point"),)
    default_experiment = Experiment(0.0, 60.0, 1e-3)

    kernel_states = ("last_index", "window_back", "window_ahead")
    #: Per maneuver, the path table the kernels index: the default geometries at class level (what
    #: the native FMU holds as constants); a block holds the table of its own parameters.
    path_tables: ClassVar[Tuple[Tuple[int, PathTable], ...]] = default_path_tables(parameters)
    native_options: ClassVar[Dict[str, Tuple[tuple, str]]] = {
        p.name: ((p.default,), "the native FMU holds the path tables of the default geometries as constants")
        for p in parameters if any(p.name in names for names in GEOMETRY.values())}

    def kernel_check(self, ops: Any) -> None:
        lowest = self.v_d0 ** 2 - self.s_alpha * self.s_half_length ** 2 / 8.0
        ops.require(ops.logical_or(self.maneuver != 0, ops.logical_not(lowest <= 0.0)),
                    "the S-curve speed plan with v_d0 = {:g} m/s, s_alpha = {:g} 1/s2 and s_half_length = {:g} m "
                    "reaches v_d^2 = {:g} <= 0; need v_d0^2 > s_alpha s_half_length^2 / 8",
                    self.v_d0, self.s_alpha, self.s_half_length, lowest)

    @classmethod
    def interprets_kernels(cls, values: Dict[str, Any]) -> bool:
        # the generated kernels hold the default geometries' tables (as the native FMU does); a block
        # with another geometry runs its kernels interpreted, on its own table
        return any(values[name] != option[0][0] for name, option in cls.native_options.items())

    def initialize(self) -> None:
        self.path = path_of(self.maneuver, self.__getattribute__)
        self.path_tables = ((self.maneuver, self.path),)
        super().initialize()

    def kernel_init(self, ops: Any) -> None:
        self.last_index = 0
        self.window_back = ops.floor(self.search_back / self.ds + 1e-9)
        self.window_ahead = ops.floor(self.search_ahead / self.ds + 1e-9)

    def start_pose(self, e_d0: float, e_psi0: float) -> Tuple[float, float, float]:
        """World pose (x0, y0, psi0) of a vehicle at path point s = 0 shifted by ``e_d0`` (m) along the
        left normal, heading ``e_psi0`` (rad) from the path (spec §2.6)."""
        path = self.path
        return (path.x[0] - e_d0 * path.sin_psi[0], path.y[0] + e_d0 * path.cos_psi[0], path.psi[0] + e_psi0)

    # ------------------------------------------------------------------ kernels
    def _on_path(self, ops: Any, compute: Callable[[PathTable], Any]) -> Any:
        """``compute(path)`` on the path table of the block's maneuver (a branch per table held)."""
        tables = self.path_tables

        def from_table(k: int) -> Any:
            maneuver, path = tables[k]
            if k == len(tables) - 1:
                return compute(path)
            return ops.cond(self.maneuver == maneuver, lambda: compute(path), lambda: from_table(k + 1))

        return from_table(0)

    def _nearest(self, ops: Any, path: PathTable) -> Any:
        return nearest_sample(ops, path, self.x, self.y, self.last_index, self.window_back, self.window_ahead)

    def _projection(self, ops: Any, path: PathTable) -> Tuple[Any, ...]:
        """(s, e_d, psi_s, kappa, dkappa/ds, x_ref, y_ref) of the vehicle's projection on ``path``."""
        i = self._nearest(ops, path)
        x_i = ops.index(path.x, i)
        y_i = ops.index(path.y, i)
        px = self.x - x_i
        py = self.y - y_i
        c = ops.index(path.cos_psi, i)
        sn = ops.index(path.sin_psi, i)
        along = px * c + py * sn
        e_d = py * c - px * sn
        ds = path.ds
        s = i * ds + along
        j = floor_divide(ops, s, ds)
        last = path.count - 2
        j = ops.where(j < 0, 0, ops.where(j > last, last, j))
        w = (s - j * ds) / ds

        def interpolated(column: Sequence[float]) -> Any:
            here = ops.index(column, j)
            return here + w * (ops.index(column, j + 1) - here)

        return (s, e_d, interpolated(path.psi), interpolated(path.kappa), interpolated(path.dkappa),
                x_i + along * c, y_i + along * sn)

    def kernel_outputs(self, ops: Any) -> None:
        s, e_d, psi_s, kappa, dkappa, x_ref, y_ref = self._on_path(ops, lambda path: self._projection(ops, path))
        v_plan, v_plan_dot = scurve_speed_plan(ops, s, self.v_d0, self.s_half_length, self.s_alpha)
        scurve = self.maneuver == 0
        self.s_path = s
        self.e_d = e_d
        self.e_psi = wrap_angle(self.psi - psi_s)
        self.kappa = kappa
        self.dkappa_ds = dkappa
        self.v_s = self.vx / (1.0 - e_d * kappa)
        self.v_d = ops.where(scurve, v_plan, self.v_d0)
        self.v_d_dot = ops.where(scurve, v_plan_dot, 0.0)
        self.x_ref = x_ref
        self.y_ref = y_ref
        self.psi_ref = psi_s

    def kernel_advance(self, ops: Any, t: Any, h: Any) -> None:
        self.last_index = self._on_path(ops, lambda path: self._nearest(ops, path))
