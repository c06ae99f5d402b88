"""Write the sixteen AGV scenario files of spec §7.2 (2 maneuvers x 2 initial conditions x 4 controllers).

Usage (from the repository root)::

    python scenarios/agv/generate_scenarios.py

The case data live in ``ftc_fmu/controllers/agv_comparison.py``; ``tests/test_agv_fmus.py``
checks that the files here are up to date with it.
"""

from pathlib import Path

from ftc_fmu.controllers.agv_comparison import all_cases, case_name, scenario_toml

HERE = Path(__file__).resolve().parent


def main() -> None:
    for case in all_cases():
        path = HERE / f"{case_name(*case)}.toml"
        path.write_text(scenario_toml(*case), encoding="utf-8")
        print(path.relative_to(HERE.parents[1]))


if __name__ == "__main__":
    main()
