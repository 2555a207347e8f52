"""The main job behind ``make demo``: the paper's case study (§3) on built-in defaults.

The paper's heavy vehicle (Table 2) crosses a 3.6 m long, 7 cm high trapezoidal hump and a
sinusoidal hump of the same length and height at 8 m/s. The paper does not give the
trapezoid's ramp length; the demo assumes 1.0 m ramps (a 7 % slope, close to the sinusoidal
hump's steepest slope π h / L = 6.1 %).

Run ``python -m roadvib.demo --output out``.
"""

from __future__ import annotations

import argparse
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadvib import profiles
from roadvib.loads import MovingLoads
from roadvib.vehicles import HalfCar

SPEED = 8.0  # [m/s]
HUMP_HEIGHT = 0.07  # [m]
HUMP_LENGTH = 3.6  # [m]
TRAPEZOID_RAMP = 1.0  # [m] (assumed; not given in the paper)
HUMP_START = 20.0  # [m]
ROAD_LENGTH = 45.0  # [m]


@dataclass(frozen=True)
class Case:
    """One hump shape and the axle loads it produces."""

    name: str
    profile: profiles.Profile
    loads: MovingLoads


def hump_cases(speed: float = SPEED) -> list[Case]:
    """Axle loads of the heavy vehicle over the two humps of the paper's case study."""
    base = profiles.flat(ROAD_LENGTH)
    humps = {
        "trapezoidal": profiles.trapezoidal_hump(
            HUMP_HEIGHT, HUMP_LENGTH, TRAPEZOID_RAMP, HUMP_START
        ),
        "sinusoidal": profiles.sinusoidal_hump(HUMP_HEIGHT, HUMP_LENGTH, HUMP_START),
    }
    vehicle = HalfCar.heavy_vehicle()
    cases = []
    for name, hump in humps.items():
        road = base + hump
        cases.append(Case(name, road, vehicle.axle_loads(road, speed)))
    return cases


def write_axle_loads_csv(case: Case, path: Path) -> None:
    """Axle positions [m] and contact forces [N] against time [s], one row per sample."""
    loads = case.loads
    columns = [loads.time]
    header = ["time_s"]
    for j in range(loads.n_axles):
        columns += [loads.position[j], loads.force[j]]
        header += [f"axle{j + 1}_position_m", f"axle{j + 1}_force_N"]
    np.savetxt(
        path,
        np.column_stack(columns),
        delimiter=",",
        header=",".join(header),
        comments="",
        fmt="%.6g",
    )


def plot_axle_loads(cases: list[Case], path: Path) -> None:
    """Profile and dynamic axle loads of each hump against the front-axle position."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_profile, ax_front, ax_rear) = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for case in cases:
        ax_profile.plot(case.profile.x, case.profile.z * 1e3, label=case.name)
        for ax, j in ((ax_front, 0), (ax_rear, 1)):
            ax.plot(case.loads.position[j], case.loads.dynamic_force[j] / 1e3, label=case.name)
    ax_profile.set_ylabel("elevation [mm]")
    ax_profile.set_title("Heavy vehicle (paper Table 2) at 8 m/s over 3.6 m × 7 cm humps")
    ax_front.set_ylabel("front dynamic load [kN]")
    ax_rear.set_ylabel("rear dynamic load [kN]")
    ax_rear.set_xlabel("axle position along the road x [m]")
    ax_rear.set_xlim(HUMP_START - 5, HUMP_START + HUMP_LENGTH + 15)
    for ax in (ax_profile, ax_front, ax_rear):
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=Path("out"), help="output folder")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    out = args.output
    out.mkdir(parents=True, exist_ok=True)

    cases = hump_cases()
    print("Generation: heavy vehicle (paper Table 2) at 8 m/s, 3.6 m x 7 cm humps")
    print(
        f"  static axle loads front/rear: {cases[0].loads.static_force[0] / 1e3:.1f} / "
        f"{cases[0].loads.static_force[1] / 1e3:.1f} kN"
    )
    print(f"  {'hump':<12} {'peak dynamic load front [kN]':>30} {'rear [kN]':>10}")
    for case in cases:
        peak = case.loads.peak_dynamic_force / 1e3
        print(f"  {case.name:<12} {peak[0]:>30.1f} {peak[1]:>10.1f}")
        write_axle_loads_csv(case, out / f"axle_loads_{case.name}.csv")
    plot_axle_loads(cases, out / "axle_loads.png")
    print(
        f"  wrote {out / 'axle_loads_trapezoidal.csv'}, {out / 'axle_loads_sinusoidal.csv'}, "
        f"{out / 'axle_loads.png'}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
