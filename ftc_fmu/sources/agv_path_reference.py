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
the only state is the index of the last projection, which advances in :meth:`advance`.
"""

from __future__ import annotations

import math
from typing import Tuple

from ..core import Block, Experiment, Input, Output, Parameter, State
from .agv_paths import PathTable, dlc_path, scurve_path, scurve_speed_plan

MANEUVERS = {0: "S-curve (clothoid bends, variable speed)", 1: "double lane change (constant speed)"}
_XY = ("x", "y")


def wrap_angle(angle: float) -> float:
    """``angle`` wrapped into [-pi, pi) (rad)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def nearest_sample(path: PathTable, x: float, y: float, start: int, back: int, ahead: int) -> int:
    """Index of the path sample nearest to (x, y) found by descent from ``start``.

    The search moves one sample at a time while the squared distance decreases, staying within
    ``[start - back, start + ahead]`` and the table.
    """
    xs, ys = path.x, path.y
    last = path.count - 1
    lo = start - back if start - back > 0 else 0
    hi = start + ahead if start + ahead < last else last
    i = start if start < hi else hi
    dx = x - xs[i]
    dy = y - ys[i]
    best = dx * dx + dy * dy
    moved = False
    while i < hi:
        dx = x - xs[i + 1]
        dy = y - ys[i + 1]
        d = dx * dx + dy * dy
        if d >= best:
            break
        best = d
        i += 1
        moved = True
    if not moved:
        while i > lo:
            dx = x - xs[i - 1]
            dy = y - ys[i - 1]
            d = dx * dx + dy * dy
            if d >= best:
                break
            best = d
            i -= 1
    return i


class AgvPathReference(Block):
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

    def check_parameters(self) -> None:
        if self.maneuver == 0:
            lowest = self.v_d0 ** 2 - self.s_alpha * self.s_half_length ** 2 / 8.0
            if lowest <= 0.0:
                raise self.parameter_error(
                    f"the S-curve speed plan with v_d0 = {self.v_d0:g} m/s, s_alpha = {self.s_alpha:g} 1/s2 and "
                    f"s_half_length = {self.s_half_length:g} m reaches v_d^2 = {lowest:g} <= 0; need "
                    f"v_d0^2 > s_alpha s_half_length^2 / 8")

    def initialize(self) -> None:
        if self.maneuver == 0:
            self.path = scurve_path(float(self.s_half_length), float(self.s_kappa_max), float(self.s_leadout),
                                    float(self.ds))
        else:
            self.path = dlc_path(float(self.dlc_stretch), float(self.dlc_dy1), float(self.dlc_dy2),
                                 float(self.dlc_dx1), float(self.dlc_dx2), float(self.dlc_xs1), float(self.dlc_xs2),
                                 float(self.dlc_x_end), float(self.ds))
        self.last_index = 0
        self._back = int(math.floor(self.search_back / self.ds + 1e-9))
        self._ahead = int(math.floor(self.search_ahead / self.ds + 1e-9))

    def start_pose(self, e_d0: float, e_psi0: float) -> Tuple[float, float, float]:
        """World pose (x0, y0, psi0) of a vehicle at path point s = 0 shifted by ``e_d0`` (m) along the
        left normal, heading ``e_psi0`` (rad) from the path (spec §2.6)."""
        path = self.path
        return (path.x[0] - e_d0 * path.sin_psi[0], path.y[0] + e_d0 * path.cos_psi[0], path.psi[0] + e_psi0)

    def _index(self) -> int:
        return nearest_sample(self.path, self.x, self.y, self.last_index, self._back, self._ahead)

    def update_outputs(self) -> None:
        path = self.path
        i = self._index()
        px = self.x - path.x[i]
        py = self.y - path.y[i]
        c = path.cos_psi[i]
        sn = path.sin_psi[i]
        along = px * c + py * sn
        e_d = py * c - px * sn
        s = path.s[i] + along
        j = int(s // path.ds)
        last = path.count - 2
        j = 0 if j < 0 else (last if j > last else j)
        w = (s - path.s[j]) / path.ds
        psi_s = path.psi[j] + w * (path.psi[j + 1] - path.psi[j])
        kappa = path.kappa[j] + w * (path.kappa[j + 1] - path.kappa[j])
        dkappa = path.dkappa[j] + w * (path.dkappa[j + 1] - path.dkappa[j])
        if self.maneuver == 0:
            v_d, v_d_dot = scurve_speed_plan(s, self.v_d0, self.s_half_length, self.s_alpha)
        else:
            v_d, v_d_dot = self.v_d0, 0.0
        self.s_path = s
        self.e_d = e_d
        self.e_psi = wrap_angle(self.psi - psi_s)
        self.kappa = kappa
        self.dkappa_ds = dkappa
        self.v_s = self.vx / (1.0 - e_d * kappa)
        self.v_d = v_d
        self.v_d_dot = v_d_dot
        self.x_ref = path.x[i] + along * c
        self.y_ref = path.y[i] + along * sn
        self.psi_ref = psi_s

    def advance(self, t: float, h: float) -> None:
        self.last_index = self._index()
