"""The AGV path-following test cases and the comparison of the four steering controllers (AGV spec §6-§7).

Sixteen cases: two maneuvers (S-curve on a dry road, double lane change on a wet road) x two
initial conditions (+ and -) x four steering controllers (PPC-FTC, PPC, CBC-FTC, CBC), all with the
same speed controller and the same actuator faults (steering gain 1 + 0.8 sin t, traction loss
eta_T = 0.2, both from t = 0).

This module holds the case data once, for everything that runs the cases:

* :func:`component_parameters` - the parameters of each component of a case, by component name
  (the monolithic diagram and the scenario files ``scenarios/agv/*.toml`` are built from it);
* :data:`CONNECTIONS` - the signal links, with the fault component each command line runs through;
* :func:`build_diagram` / :func:`run_case` - the monolithic closed loop (``BlockDiagram``, the same
  Gauss-Seidel semantics as the co-simulation master) and its run;
* :func:`case_metrics` - the figures of spec §7.2 from a run's signals;
* :func:`run_comparison`, :func:`comparison_markdown`, :func:`write_comparison_csv` - the table of
  all sixteen runs.

Component names: ``vehicle`` (:class:`~ftc_fmu.plants.agv_vehicle.AgvVehicle`), ``path``
(:class:`~ftc_fmu.sources.agv_path_reference.AgvPathReference`), ``steering``
(:class:`~ftc_fmu.controllers.agv_path_controller.AgvPathController`), ``speed``
(:class:`~ftc_fmu.controllers.agv_velocity_controller.AgvVelocityController`), ``steer_fault`` and
``traction_fault`` (one-channel actuator fault blocks of :mod:`ftc_fmu.faults`).
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

from ..core import BlockDiagram
from ..faults import ActuatorFault1
from ..plants.agv_vehicle import AgvVehicle, nominal_lateral_coefficients
from ..sources.agv_path_reference import AgvPathReference
from .agv_path_controller import AgvPathController
from .agv_velocity_controller import AgvVelocityController

#: Communication step of every case (s), spec §6.
STEP = 1e-3
#: A run counts as diverged (spun out) from the first communication point with |e_d| above this (m);
#: the reference implementation stops there, and the metrics of a diverged run end there too.
DIVERGENCE_OFFSET = 20.0

#: Steering-controller name -> ``mode`` of the steering controller.
CONTROLLERS: Dict[str, int] = {"PPC-FTC": 0, "PPC": 1, "CBC-FTC": 2, "CBC": 3}
#: Initial-condition labels; file-name forms.
IC_NAMES = {"+": "pos", "-": "neg"}
CONTROLLER_NAMES = {"PPC-FTC": "ppc_ftc", "PPC": "ppc", "CBC-FTC": "cbc_ftc", "CBC": "cbc"}


@dataclass(frozen=True)
class Funnel:
    """Funnel constants of one loop: -alpha_lo rho < e < alpha_up rho, rho = coth(r1 t + r2) - 1 + rho_inf."""

    alpha_lo: float
    alpha_up: float
    r1: float
    r2: float
    rho_inf: float


@dataclass(frozen=True)
class Maneuver:
    """One test maneuver (spec §3, §5.1, §2.6)."""

    key: str
    title: str
    path_maneuver: int      #: ``maneuver`` parameter of the path reference
    mu: float               #: tyre-road friction
    vx0: float              #: initial speed (m/s)
    v_d0: float             #: desired speed at s = 0 (m/s)
    duration: float         #: run length (s)
    preview_funnel: Funnel
    speed_funnel: Funnel
    initial_conditions: Dict[str, Tuple[float, float]]  #: IC label -> (e_d(0) m, e_psi(0) rad)


MANEUVERS: Dict[str, Maneuver] = {
    "scurve": Maneuver("scurve", "S-curve with clothoid bends, dry road (mu = 0.85)", 0, 0.85, 35.0 / 3.6, 60.0 / 3.6,
                       60.0, Funnel(3.0, 4.0, 0.05, 0.6, 0.01), Funnel(10.0, 20.0, 0.1, 0.4, 0.05),
                       {"+": (3.0, -0.03), "-": (-2.0, 0.02)}),
    "dlc": Maneuver("dlc", "Double lane change at 60 km/h, wet road (mu = 0.5)", 1, 0.5, 50.0 / 3.6, 60.0 / 3.6,
                    20.0, Funnel(2.0, 1.0, 0.07, 0.6, 0.01), Funnel(10.0, 20.0, 0.7, 0.4, 0.01),
                    {"+": (0.8, -0.08), "-": (-1.2, 0.07)}),
}

#: Steering fault c_t = 0.8 sin(t) from t = 0 and traction loss eta_T = 0.2 from t = 0 (spec §4).
STEERING_FAULT_AMPLITUDE = 0.8
STEERING_FAULT_OMEGA = 1.0
TRACTION_LOSS = 0.2

#: (from, to, fault component on the line or None) - the fault sits between the controller and the vehicle.
CONNECTIONS: Tuple[Tuple[str, str, Optional[str]], ...] = (
    ("vehicle.x", "path.x", None),
    ("vehicle.y", "path.y", None),
    ("vehicle.psi", "path.psi", None),
    ("vehicle.vx", "path.vx", None),
    ("path.e_d", "steering.e_d", None),
    ("path.e_psi", "steering.e_psi", None),
    ("path.kappa", "steering.kappa", None),
    ("path.dkappa_ds", "steering.dkappa_ds", None),
    ("path.v_s", "steering.v_s", None),
    ("vehicle.vx", "steering.vx", None),
    ("vehicle.vy", "steering.vy", None),
    ("vehicle.yaw_rate", "steering.yaw_rate", None),
    ("vehicle.ax", "steering.ax", None),
    ("vehicle.vx", "speed.vx", None),
    ("path.v_d", "speed.v_d", None),
    ("path.e_d", "speed.e_d", None),
    ("path.kappa", "speed.kappa", None),
    ("steering.steer_column_cmd", "vehicle.steer_column_angle", "steer_fault"),
    ("speed.wheel_torque_cmd", "vehicle.wheel_torque_total", "traction_fault"),
)

#: The signals the metrics and the comparison figures need.
RECORD: Tuple[str, ...] = (
    "vehicle.x", "vehicle.y", "vehicle.delta_f", "path.x_ref", "path.y_ref", "path.e_d", "path.e_psi",
    "steering.e_p", "steering.bound_lo_p", "steering.bound_up_p", "steering.steer_column_cmd", "steering.u_saturated",
    "steering.b_hat", "steering.d_m_hat", "steering.lambda3_hat", "steering.a_hat_1", "steering.a_hat_2",
    "steering.a_hat_3", "steering.a_hat_4",
    "speed.e_v", "speed.bound_lo_v", "speed.bound_up_v", "speed.wheel_torque_cmd", "speed.bv_hat",
    "speed.d_vm_hat", "speed.lambda_v3_hat",
)


def case_name(maneuver: str, ic: str, controller: str) -> str:
    """File-name form of a case, e.g. ``scurve_pos_ppc_ftc``."""
    return f"{maneuver}_{IC_NAMES[ic]}_{CONTROLLER_NAMES[controller]}"


def all_cases() -> List[Tuple[str, str, str]]:
    """The sixteen (maneuver, IC, controller) triples in the order of spec §7.2."""
    return [(m, ic, c) for m in MANEUVERS for ic in ("+", "-") for c in CONTROLLERS]


def start_pose(maneuver: str, ic: str) -> Tuple[float, float, float]:
    """World pose (x0 m, y0 m, psi0 rad) of the vehicle at the start of a case (spec §2.6)."""
    spec = MANEUVERS[maneuver]
    path = AgvPathReference(maneuver=spec.path_maneuver, v_d0=spec.v_d0)
    return path.start_pose(*spec.initial_conditions[ic])


def component_parameters(maneuver: str, ic: str, controller: str) -> Dict[str, Dict[str, Any]]:
    """The non-default parameters of every component of a case, by component name.

    Everything that differs between cases is listed, and the fault definitions in full; all other
    parameters keep the defaults of spec §2.5 and §5.5.
    """
    spec = MANEUVERS[maneuver]
    mode = CONTROLLERS[controller]
    x0, y0, psi0 = start_pose(maneuver, ic)
    a = nominal_lateral_coefficients(1412.0, 1536.7, 1.06, 1.85, 128916.0, 85944.0, spec.vx0, 1.6)
    p, v = spec.preview_funnel, spec.speed_funnel
    return {
        "vehicle": {"mu": spec.mu, "x0": x0, "y0": y0, "psi0": psi0, "vx0": spec.vx0},
        "path": {"maneuver": spec.path_maneuver, "v_d0": spec.v_d0},
        "steering": {"mode": mode, "alpha_lo_p": p.alpha_lo, "alpha_up_p": p.alpha_up, "r1_p": p.r1, "r2_p": p.r2,
                     "rho_inf_p": p.rho_inf, "a_hat0_1": a[0], "a_hat0_2": a[1], "a_hat0_3": a[2],
                     "a_hat0_4": a[3], "lambda3_0": 1.5 if mode in (0, 2) else 1.0},
        "speed": {"alpha_lo_v": v.alpha_lo, "alpha_up_v": v.alpha_up, "r1_v": v.r1, "r2_v": v.r2,
                  "rho_inf_v": v.rho_inf},
        "steer_fault": {"effect_1": "gain", "activation_1": "always", "gain_profile_1": "sine",
                        "gain_offset_1": 0.0, "gain_amplitude_1": STEERING_FAULT_AMPLITUDE,
                        "gain_omega_1": STEERING_FAULT_OMEGA, "gain_phase_1": 0.0, "gain_t0_1": 0.0},
        "traction_fault": {"effect_1": "loe", "activation_1": "always", "rho_profile_1": "constant",
                           "rho_offset_1": 1.0 - TRACTION_LOSS},
    }


#: Block class of every component.
BLOCKS = {"vehicle": AgvVehicle, "path": AgvPathReference, "steering": AgvPathController,
          "speed": AgvVelocityController, "steer_fault": ActuatorFault1, "traction_fault": ActuatorFault1}
#: Declaration order (the spec's step order among equals: path, controllers, faults, vehicle).
COMPONENT_ORDER = ("path", "steering", "speed", "steer_fault", "traction_fault", "vehicle")


def expanded_connections() -> List[Tuple[str, str]]:
    """:data:`CONNECTIONS` with each fault component inserted (``cmd -> fault.u_1``, ``fault.y_1 -> input``)."""
    links: List[Tuple[str, str]] = []
    for source, target, through in CONNECTIONS:
        if through is None:
            links.append((source, target))
        else:
            links.append((source, f"{through}.u_1"))
            links.append((f"{through}.y_1", target))
    return links


def build_diagram(maneuver: str, ic: str, controller: str,
                  overrides: Optional[Dict[str, Dict[str, Any]]] = None) -> BlockDiagram:
    """The monolithic closed loop of a case; ``overrides`` adds or replaces parameters per component."""
    parameters = component_parameters(maneuver, ic, controller)
    for component, values in (overrides or {}).items():
        parameters[component] = {**parameters[component], **values}
    diagram = BlockDiagram()
    for name in COMPONENT_ORDER:
        diagram.add(name, BLOCKS[name](**parameters[name]))
    for source, target in expanded_connections():
        diagram.connect(source, target)
    return diagram


def run_case(maneuver: str, ic: str, controller: str, record: Sequence[str] = RECORD,
             duration: Optional[float] = None, step: float = STEP,
             overrides: Optional[Dict[str, Dict[str, Any]]] = None) -> Dict[str, np.ndarray]:
    """Run a case monolithically; arrays by signal name plus ``time`` (one row per communication point)."""
    stop = MANEUVERS[maneuver].duration if duration is None else duration
    return build_diagram(maneuver, ic, controller, overrides).run(0.0, stop, step, record=list(record))


# ---------------------------------------------------------------------------------------- metrics
def case_metrics(result: Dict[str, np.ndarray], duration: float) -> Dict[str, Any]:
    """The figures of spec §7.2 from the signals of one run (keys as in the reference JSON).

    Samples are the communication points t_0 .. t_{n-1} of the run (the point at the stop time is
    left out, as in the reference implementation). A run diverges at the first point with
    |e_d| > :data:`DIVERGENCE_OFFSET`; its metrics stop there (that point included). "t >= 10 s" and
    "second half" (t >= duration/2) windows are taken within the samples kept. A funnel holds when
    the error is strictly inside it at every sample kept.
    """
    time = np.asarray(result["time"])
    n = int(round(duration / (time[1] - time[0])))
    keep = slice(0, min(n, len(time)))
    e_d = np.asarray(result["path.e_d"])[keep]
    spun = np.nonzero(np.abs(e_d) > DIVERGENCE_OFFSET)[0]
    diverged = bool(spun.size)
    end = int(spun[0]) + 1 if diverged else e_d.size
    t = time[keep][:end]

    def signal(name: str) -> np.ndarray:
        return np.asarray(result[name])[keep][:end]

    e_d, e_psi, e_p, e_v = (signal(s) for s in ("path.e_d", "path.e_psi", "steering.e_p", "speed.e_v"))
    after10 = t >= 10.0
    second_half = t >= duration / 2.0

    def rms(x: np.ndarray, mask: Optional[np.ndarray] = None) -> float:
        x = x if mask is None else x[mask]
        return float(np.sqrt(np.mean(x * x))) if x.size else math.nan

    def peak(x: np.ndarray, mask: Optional[np.ndarray] = None) -> float:
        x = x if mask is None else x[mask]
        return float(np.max(np.abs(x))) if x.size else math.nan

    inside_p = (e_p > signal("steering.bound_lo_p")) & (e_p < signal("steering.bound_up_p"))
    inside_v = (e_v > signal("speed.bound_lo_v")) & (e_v < signal("speed.bound_up_v"))
    metrics: Dict[str, Any] = {
        "diverged": diverged, "t_end": float(t[-1]) if diverged else float(duration),
        "max_ed": peak(e_d), "rms_ed": rms(e_d), "max_epsi": peak(e_psi), "rms_epsi": rms(e_psi),
        "max_ep": peak(e_p), "rms_ep": rms(e_p), "max_ev": peak(e_v), "rms_ev": rms(e_v),
        "rms_ed_t10": rms(e_d, after10), "rms_epsi_t10": rms(e_psi, after10), "rms_ep_t10": rms(e_p, after10),
        "rms_ev_t10": rms(e_v, after10),
        "max_ed_2nd_half": peak(e_d, second_half), "max_ep_2nd_half": peak(e_p, second_half),
        "max_ev_2nd_half": peak(e_v, second_half),
        "ep_within_bounds": bool(inside_p.all()), "ev_within_bounds": bool(inside_v.all()),
        "first_ep_violation_t": None if inside_p.all() else float(t[np.argmin(inside_p)]),
        "first_ev_violation_t": None if inside_v.all() else float(t[np.argmin(inside_v)]),
        "max_u": peak(signal("steering.steer_column_cmd")),
        "frac_u_saturated": float(np.mean(signal("steering.u_saturated"))),
        "max_delta": peak(signal("vehicle.delta_f")), "max_Ta": peak(signal("speed.wheel_torque_cmd")),
    }
    return metrics


def run_comparison(cases: Optional[Iterable[Tuple[str, str, str]]] = None, keep_signals: bool = False
                   ) -> List[Dict[str, Any]]:
    """Run cases (default: all sixteen) and return one row per case: the case keys, its metrics and,
    with ``keep_signals``, the recorded signals under ``"signals"``."""
    rows = []
    for maneuver, ic, controller in (cases or all_cases()):
        result = run_case(maneuver, ic, controller)
        row: Dict[str, Any] = {"maneuver": maneuver, "ic": ic, "controller": controller, "dt": STEP,
                               "T": MANEUVERS[maneuver].duration}
        row.update(case_metrics(result, MANEUVERS[maneuver].duration))
        if keep_signals:
            row["signals"] = result
        rows.append(row)
    return rows


# ---------------------------------------------------------------------------------------- the table
#: Columns of the comparison table: (key, heading, format).
TABLE_COLUMNS: Tuple[Tuple[str, str, str], ...] = (
    ("max_ed", "max\\|e_d\\| m", "{:.3f}"), ("rms_ed", "RMS e_d m", "{:.3f}"),
    ("max_epsi", "max\\|e_ψ\\| rad", "{:.3f}"), ("rms_epsi", "RMS e_ψ rad", "{:.3f}"),
    ("rms_ep_t10", "RMS e_p (t≥10 s) m", "{:.4f}"), ("max_ep_2nd_half", "max\\|e_p\\| 2nd half m", "{:.3f}"),
    ("max_ev", "max\\|e_v\\| m/s", "{:.3f}"), ("rms_ev", "RMS e_v m/s", "{:.3f}"),
    ("first_ep_violation_t", "e_p in funnel", ""), ("ev_within_bounds", "e_v in funnel", ""),
    ("max_u", "max\\|u\\| rad", "{:.2f}"), ("max_delta", "max\\|δ_f\\| rad", "{:.3f}"),
    ("max_Ta", "max\\|T_a\\| N m", "{:.0f}"),
)


def _cell(row: Dict[str, Any], key: str, fmt: str) -> str:
    if key == "first_ep_violation_t":
        return "yes" if row["ep_within_bounds"] else f"no ({row[key]:.2f} s)"
    if key == "ev_within_bounds":
        return "yes" if row[key] else "no"
    text = fmt.format(row[key])
    if key == "max_u" and row["frac_u_saturated"] > 0.0:
        text += f" (sat {100.0 * row['frac_u_saturated']:.1f} %)"
    if key == "max_ed" and row["diverged"]:
        text += f" (spun out at {row['t_end']:.2f} s)"
    return text


def comparison_markdown(rows: Sequence[Dict[str, Any]], reference: Optional[Sequence[Dict[str, Any]]] = None) -> str:
    """The comparison table in markdown, like spec §7.2; with ``reference`` rows (the reference JSON)
    each RMS e_p (t ≥ 10 s) cell also shows the reference value."""
    ref = {(r["maneuver"], r["ic"], r["controller"]): r for r in (reference or ())}
    head = ["man.", "IC", "ctrl"] + [h for _, h, _ in TABLE_COLUMNS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        cells = ["S" if row["maneuver"] == "scurve" else "DLC", row["ic"], row["controller"]]
        for key, _, fmt in TABLE_COLUMNS:
            text = _cell(row, key, fmt)
            other = ref.get((row["maneuver"], row["ic"], row["controller"]))
            if other is not None and key == "rms_ep_t10":
                text += f" (ref {other[key]:.4f})"
            cells.append(text)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


#: CSV columns: the case keys and every metric.
CSV_COLUMNS = ("maneuver", "ic", "controller", "dt", "T", "diverged", "t_end", "max_ed", "rms_ed", "max_epsi",
               "rms_epsi", "max_ep", "rms_ep", "max_ev", "rms_ev", "rms_ed_t10", "rms_epsi_t10", "rms_ep_t10",
               "rms_ev_t10", "max_ed_2nd_half", "max_ep_2nd_half", "max_ev_2nd_half", "ep_within_bounds",
               "ev_within_bounds", "first_ep_violation_t", "first_ev_violation_t", "max_u", "frac_u_saturated",
               "max_delta", "max_Ta")


def write_comparison_csv(rows: Sequence[Dict[str, Any]], path: Path) -> None:
    """Write the comparison rows to ``path`` (CSV, one row per case, :data:`CSV_COLUMNS`)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(CSV_COLUMNS)
        for row in rows:
            writer.writerow(["" if row[c] is None else row[c] for c in CSV_COLUMNS])


# ---------------------------------------------------------------------------------------- scenario files
#: FMU of every component (the slave scripts in ``fmus/``).
FMUS = {"path": "agv_path_reference", "steering": "agv_path_controller", "speed": "agv_velocity_controller",
        "steer_fault": "actuator_fault_1", "traction_fault": "actuator_fault_1", "vehicle": "agv_vehicle"}

#: Figure set of every scenario: (name, title, panels). A panel is (signals, ylabel) against time, or
#: (signals, ylabel, options) with further panel keys of the scenario format (labels, bounds, ...);
#: ``x`` plots the signals against that signal instead of time (a plane plot: Y against X).
_FUNNEL_P = {"bounds": ["steering.bound_lo_p", "steering.bound_up_p"],
             "labels": {"steering.e_p": "$e_p$", "steering.bound_lo_p": "funnel"}}
_FUNNEL_V = {"bounds": ["speed.bound_lo_v", "speed.bound_up_v"],
             "labels": {"speed.e_v": "$e_v$", "speed.bound_lo_v": "funnel"}}
FIGURES: Tuple[Tuple[str, str, Tuple[Tuple[Any, ...], ...]], ...] = (
    ("track", "Path and vehicle track", (
        (("path.y_ref", "vehicle.y"), "Y [m]", {"x": ["path.x_ref", "vehicle.x"], "xlabel": "X [m]",
                                                 "title": "path (foot point of the CG's projection) and vehicle CG track",
                                                 "labels": ["path", "vehicle"]}),
        (("path.e_d",), "e_d [m]", {"labels": ["$e_d$"]}),
        (("path.e_psi",), "e_psi [rad]", {"labels": ["$e_\\psi$"]}))),
    ("preview_error", "Preview error e_p in its funnel", (
        (("steering.e_p",), "e_p [m]", _FUNNEL_P),
        (("steering.e_p",), "e_p [m]", {**_FUNNEL_P, "ylim": [-0.3, 0.3], "title": "zoom on +-0.3 m"}),
        (("steering.z_p",), "z_p [-]", {"labels": ["$z_p$"]}),
        (("steering.h",), "h [m/s]", {"labels": ["$h$"]}))),
    ("speed", "Speed and speed error e_v in its funnel", (
        (("vehicle.vx", "path.v_d"), "speed [m/s]", {"labels": ["$v_x$", "$v_d$"]}),
        (("speed.e_v",), "e_v [m/s]", _FUNNEL_V),
        (("speed.e_v",), "e_v [m/s]", {**_FUNNEL_V, "ylim": [-0.6, 1.1], "title": "zoom"}))),
    ("commands", "Steering and torque commands, before and after the faults", (
        (("steering.steer_column_cmd", "steer_fault.y_1"), "u [rad]",
         {"labels": ["command $u$", "after the steering fault"]}),
        (("vehicle.delta_f",), "delta_f [rad]", {"labels": ["$\\delta_f$"]}),
        (("steer_fault.rho_1", "traction_fault.rho_1"), "fault factor [-]",
         {"labels": ["steering gain $1 + c_t$", "traction $1 - \\eta_T$"]}),
        (("speed.wheel_torque_cmd", "traction_fault.y_1"), "T_a [N m]",
         {"labels": ["command $T_a$", "after the traction fault"]}))),
    ("estimates", "Adaptive estimates", (
        (("steering.b_hat",), "b_hat [s^2]", {"labels": ["$\\hat b$"]}),
        (("steering.a_hat_1", "steering.a_hat_2", "steering.a_hat_3", "steering.a_hat_4"), "A_hat [-]",
         {"labels": ["$\\hat a_1$", "$\\hat a_2$", "$\\hat a_3$", "$\\hat a_4$"]}),
        (("steering.d_m_hat", "steering.lambda3_hat"), "d_m_hat, lambda3_hat",
         {"labels": ["$\\hat d_m$", "$\\hat\\lambda_3$"]}),
        (("speed.bv_hat",), "bv_hat [kg m]", {"labels": ["$\\hat b_v$"]}),
        (("speed.d_vm_hat", "speed.lambda_v3_hat"), "d_vm_hat, lambda_v3_hat",
         {"labels": ["$\\hat d_{vm}$", "$\\hat\\lambda_{v3}$"]}))),
)

#: Equal X and Y scales in the plane panels: the S-curve's bends (about 400 m by 200 m) keep their true
#: shape; the DLC's lateral motion (about 4 m over 330 m of road) would be a flat line at equal scales.
PLANE_EQUAL_ASPECT = {"scurve": True, "dlc": False}


def figure_panels(maneuver: str) -> List[Tuple[str, str, List[Dict[str, Any]]]]:
    """The figures of a maneuver's scenarios: (name, title, panels as scenario-format tables)."""
    figures = []
    for name, title, panels in FIGURES:
        tables = []
        for signals, ylabel, *options in panels:
            table: Dict[str, Any] = {"signals": list(signals)}
            extra = dict(options[0]) if options else {}
            if "x" in extra:
                table["x"] = extra.pop("x")
                table["xlabel"] = extra.pop("xlabel")
                table["equal_aspect"] = PLANE_EQUAL_ASPECT[maneuver]
            table["ylabel"] = ylabel
            table.update(extra)
            tables.append(table)
        figures.append((name, title, tables))
    return figures


def scenario_record() -> List[str]:
    """Signals a scenario records: everything its figures, its metrics and the comparison need."""
    signals: List[str] = list(RECORD)
    for _, _, panels in FIGURES:
        for group, _, *options in panels:
            signals.extend(group)
            if options and "x" in options[0]:
                x = options[0]["x"]
                signals.extend([x] if isinstance(x, str) else x)
            if options:
                signals.extend(b for b in options[0].get("bounds", []) if isinstance(b, str))
    signals.extend(("steering.ppc_violation", "speed.ppc_violation_v"))
    return list(dict.fromkeys(signals))


def scenario_metrics(maneuver: str) -> Dict[str, Dict[str, Any]]:
    """The ``[metrics]`` of a scenario: the figures of spec §7.2 the orchestrator can compute."""
    half = MANEUVERS[maneuver].duration / 2.0
    return {
        "max_ed": {"kind": "max_abs", "signal": "path.e_d"},
        "rms_ed": {"kind": "rms", "signal": "path.e_d"},
        "max_epsi": {"kind": "max_abs", "signal": "path.e_psi"},
        "rms_epsi": {"kind": "rms", "signal": "path.e_psi"},
        "rms_ep_t10": {"kind": "rms", "signal": "steering.e_p", "after": 10.0},
        "max_ep_2nd_half": {"kind": "max_abs", "signal": "steering.e_p", "after": half},
        "max_ev": {"kind": "max_abs", "signal": "speed.e_v"},
        "rms_ev": {"kind": "rms", "signal": "speed.e_v"},
        "max_u": {"kind": "max_abs", "signal": "steering.steer_column_cmd"},
        "max_delta": {"kind": "max_abs", "signal": "vehicle.delta_f"},
        "max_Ta": {"kind": "max_abs", "signal": "speed.wheel_torque_cmd"},
        "ep_funnel": {"kind": "violations", "signal": "steering.e_p", "lower": "steering.bound_lo_p",
                      "upper": "steering.bound_up_p"},
        "ev_funnel": {"kind": "violations", "signal": "speed.e_v", "lower": "speed.bound_lo_v",
                      "upper": "speed.bound_up_v"},
    }


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):  # keys that are not bare TOML keys (e.g. "steering.e_p") are quoted
        return "{ " + ", ".join(f"{k if re.fullmatch(r'[A-Za-z0-9_-]+', k) else _toml_value(k)} = {_toml_value(v)}"
                                for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {value!r} to TOML")


def scenario_toml(maneuver: str, ic: str, controller: str) -> str:
    """The scenario file of a case (``scenarios/agv/<case_name>.toml``) as TOML text."""
    spec = MANEUVERS[maneuver]
    name = case_name(maneuver, ic, controller)
    e_d0, e_psi0 = spec.initial_conditions[ic]
    lines = [
        f"# AGV path following (spec agv_path_following.md): {spec.title},",
        f"# initial condition {ic} (e_d(0) = {e_d0:g} m, e_psi(0) = {e_psi0:g} rad), steering controller {controller}.",
        "# Faults: steering gain 1 + 0.8 sin(t), traction loss eta_T = 0.2, both from t = 0.",
        "# Generated by scenarios/agv/generate_scenarios.py from ftc_fmu/controllers/agv_comparison.py: do not edit.",
        "",
        "[experiment]",
        "start = 0.0",
        f"stop = {_toml_value(spec.duration)}",
        f"step = {_toml_value(STEP)}",
        'algorithm = "gauss-seidel"',
        "",
        "[output]",
        f'folder = "results/agv/{name}"',
        "record = [",
    ]
    lines += [f"    {_toml_value(s)}," for s in scenario_record()]
    lines += ["]", "decimation = 1", ""]
    parameters = component_parameters(maneuver, ic, controller)
    for component in COMPONENT_ORDER:
        lines += [f"[components.{component}]", f"fmu = {_toml_value(FMUS[component])}",
                  f"parameters = {_toml_value(parameters[component])}", ""]
    for source, target, through in CONNECTIONS:
        lines += ["[[connections]]", f"from = {_toml_value(source)}", f"to = {_toml_value(target)}"]
        if through is not None:
            lines.append(f"through = {_toml_value(through)}")
        lines.append("")
    for figure, title, panels in figure_panels(maneuver):
        lines += ["[[figures]]", f"name = {_toml_value(figure)}", f"title = {_toml_value(f'{title} ({name})')}"]
        for panel in panels:
            lines.append("[[figures.panels]]")
            lines += [f"{key} = {_toml_value(value)}" for key, value in panel.items()]
        lines.append("")
    lines.append("[metrics]")
    lines += [f"{key} = {_toml_value(value)}" for key, value in scenario_metrics(maneuver).items()]
    return "\n".join(lines) + "\n"
