"""Benchmark: the fatigue a 1 Hz log misses against a 10 Hz one (issue 22, item 4).

A loaded rear strut (LR of the ``cat-797b`` profile at its 1 g force, 2080 kN) drives over
random roads of ISO 8608 classes. Its response is haulcli's two-mass model (thesis
[7.2]–[7.3], :mod:`haulcli.models.dynamics`, built by :func:`haulcli.pipeline.simulation.setup`):
the model is linear, so the long runs are integrated exactly as a linear system
(``scipy.signal.lsim`` of the same equations, 200 Hz, the road linear between samples),
and the first ``--check`` seconds of each speed's first road are also run through
:func:`haulcli.models.dynamics.simulate` itself to show the two agree. The strut force is
what the strut carries, spring and damper, ``F − m1 x1''``.

The response is logged at 10 Hz (every 20th sample) and decimated to 1 Hz the three ways
``--resample`` offers: the last sample of each second (every 10th, a 1 Hz logger), the
per-second mean and the per-second maximum. Each series is rainflow counted
(:mod:`haulcli.models.fatigue`, ASTM E1049-85) and its damage summed on the profile's
S-N curve (slope 3; the ratios do not depend on the curve's reference, and there is no
endurance limit); slope 5 is shown beside it. Printed per road and speed, as the mean
over ``--seeds`` roads (and the range): the cycles counted, the damage ratio 1 Hz / 10 Hz,
and the equivalent-range ratio (``N_eq`` the log's seconds for both, so it is the damage
ratio to the power 1/3). The 200 Hz row is the response itself, against which the 10 Hz
log also falls short.

The road: ISO 8608 displacement spectrum ``G_d(n) = G_d(n0) (n / n0)^-2``, n0 = 0.1
cycle/m, ``G_d(n0)`` the class's geometric mean (B 64e-6, C 256e-6, D 1024e-6 m³), random
phases, wavelengths from 1 m (shorter ones the 3.84 m tire's contact patch swallows,
an assumption) to 90 m. Usage:
``python benchmarks/fatigue_rate.py [--seconds N] [--seeds N] [--check S] [--road C]
[--speeds 10,20,30,50]``. In a linear model a rougher class scales the forces and every
range alike, so the ratios depend on the speed, not on the class, until the strut meets
its stop (the run then stops: it is no longer linear).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy import signal

from haulcli.models import dynamics, fatigue
from haulcli.models.suspension import N_PER_KN
from haulcli.pipeline import simulation
from haulcli.profiles import load_truck

#: ISO 8608 classes: G_d(n0) at n0 = 0.1 cycle/m, the class's geometric mean. [m³]
ROAD_CLASSES = {"B": 64e-6, "C": 256e-6, "D": 1024e-6}
#: The response's own rate, and the logger's. [Hz]
RATE, LOGGER = 200, 10
#: Spatial step of the road, and its band of wavelengths. [m]
DX, SHORTEST, LONGEST = 0.05, 1.0, 90.0


def road_profile(rng: np.random.Generator, length: float, g0: float) -> np.ndarray:
    """A random ISO 8608 road of ``G_d(n0) = g0`` every ``DX`` m, starting at 0. [m]"""
    count = int(length / DX)
    n = np.fft.rfftfreq(count, DX)
    band = (n >= 1 / LONGEST) & (n <= 1 / SHORTEST)
    psd = np.zeros_like(n)
    psd[band] = g0 * (n[band] / 0.1) ** -2.0
    amplitude = np.sqrt(2.0 * psd * (n[1] - n[0]))
    phase = rng.uniform(0.0, 2.0 * np.pi, n.size)
    elevation = np.fft.irfft(amplitude * np.exp(1j * phase) * count / 2.0, n=count)
    return elevation - elevation[0]


def linear_system(model: dynamics.QuarterTruck) -> signal.StateSpace:
    """[7.2]–[7.3] about the static equilibrium: state (x1, x2, v1, v2), input the road
    ``w`` (downward), outputs the strut force's change [N] and the strut travel's [m]."""
    k1, b1, k2 = (
        model.strut_stiffness * N_PER_KN,
        model.strut_damping * N_PER_KN,
        model.tire_stiffness * N_PER_KN,
    )
    m1, m2 = model.sprung_mass, model.unsprung_mass
    a = [
        [0, 0, 1, 0],
        [0, 0, 0, 1],
        [-k1 / m1, k1 / m1, -b1 / m1, b1 / m1],
        [k1 / m2, -(k1 + k2) / m2, b1 / m2, -b1 / m2],
    ]
    b = [[0], [0], [0], [k2 / m2]]
    c = [[k1, -k1, b1, -b1], [1, -1, 0, 0]]
    return signal.StateSpace(a, b, c, [[0], [0]])


def response(setup, elevation: np.ndarray, speed: float, seconds: float):
    """Strut force [kN] and travel [m] at ``RATE`` Hz over ``seconds`` at ``speed`` m/s."""
    t = np.arange(int(seconds * RATE)) / RATE
    distance = np.arange(elevation.size) * DX
    w = -np.interp(speed * t, distance, elevation)  # the model's downward road
    _, out, _ = signal.lsim(linear_system(setup.model), w, t)
    force = setup.model.force + out[:, 0] / N_PER_KN
    return t, force, setup.model.static_strut_travel + out[:, 1]


def check(setup, elevation: np.ndarray, speed: float, seconds: float) -> float:
    """Largest difference between :func:`response` and haulcli's own
    :func:`~haulcli.models.dynamics.simulate` over the first ``seconds``. [kN]"""
    distance = np.arange(elevation.size) * DX
    m = setup.model
    run = dynamics.simulate(
        m,
        lambda t: np.interp(speed * np.asarray(t), distance, elevation),
        duration=seconds,
        sample_interval=1 / RATE,
        stop_travel=setup.reference_stroke,
    )
    assert not run.impacts, "the strut met its stop: not a linear run"
    own = m.force - m.sprung_mass * run.sprung_acceleration / N_PER_KN
    _, force, _ = response(setup, elevation, speed, seconds + 1)
    return float(np.abs(own - force[: own.size]).max())


def logged(force: np.ndarray) -> dict:
    """The response as the loggers see it: 200 Hz, 10 Hz and the three 1 Hz decimations."""
    ten = force[:: RATE // LOGGER]
    seconds = ten[: ten.size // LOGGER * LOGGER].reshape(-1, LOGGER)
    return {
        "200 Hz": force,
        "10 Hz": ten,
        "1 Hz last": seconds[:, -1],
        "1 Hz mean": seconds.mean(axis=1),
        "1 Hz max": seconds.max(axis=1),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=1800.0, help="log length per road")
    parser.add_argument("--seeds", type=int, default=5, help="random roads per case")
    parser.add_argument("--check", type=float, default=10.0, help="seconds run by simulate")
    parser.add_argument("--road", choices=sorted(ROAD_CLASSES), default="C", help="ISO 8608 class")
    parser.add_argument("--speeds", default="10,20,30,50", help="speeds to drive, km/h")
    args = parser.parse_args()
    truck = load_truck()
    curve = truck.fatigue
    steep = type(curve)(exponent=5.0)
    setup = simulation.setup(truck, "LR", truck.strut("LR").force_1g_kn)
    started = time.perf_counter()
    print(
        f"LR at {setup.model.force:g} kN, {args.seconds:g} s a road, {args.seeds} roads a "
        f"case; damage on slope {curve.exponent:g} ({curve.label}), slope 5 beside it"
    )
    header = (
        f"{'km/h':>5} {'series':>10} {'cycles':>8} {'D / D10':>16} "
        f"{'Seq / Seq10':>16} {'D / D10 m=5':>16}"
    )
    road_class = args.road
    for kmh in (float(v) for v in args.speeds.split(",")):
        speed = kmh / 3.6
        rows: dict = {}
        worst = 0.0
        smallest_stroke = np.inf
        for seed in range(args.seeds):
            rng = np.random.default_rng([22, seed])
            elevation = road_profile(rng, speed * args.seconds + 10.0, ROAD_CLASSES[road_class])
            if args.check > 0 and seed == 0:
                worst = max(worst, check(setup, elevation, speed, args.check))
            _, force, travel = response(setup, elevation, speed, args.seconds)
            smallest_stroke = min(smallest_stroke, setup.reference_stroke - travel.max())
            if smallest_stroke <= 0:
                raise SystemExit(f"{kmh:g} km/h: the strut meets its stop; take a smoother road")
            series = logged(force)
            cycles = {name: fatigue.count_cycles(values) for name, values in series.items()}
            base = cycles["10 Hz"]
            for name, each in cycles.items():
                rows.setdefault(name, []).append(
                    (
                        each.total,
                        curve.damage(each) / curve.damage(base),
                        curve.equivalent_range(each, args.seconds)
                        / curve.equivalent_range(base, args.seconds),
                        steep.damage(each) / steep.damage(base),
                    )
                )
        print(
            f"\nISO 8608 class {road_class} at {kmh:g} km/h: smallest stroke "
            f"{smallest_stroke * 1000:.1f} mm (stop at 0); lsim against simulate over the "
            f"first {args.check:g} s: {worst:.2g} kN at most"
        )
        print(header)
        for name, values in rows.items():
            v = np.array(values)
            cells = [f"{v[:, 0].mean():8.0f}"]
            for column in (1, 2, 3):
                c = v[:, column]
                cells.append(f"{c.mean():6.3f} {c.min():4.2f}-{c.max():4.2f}")
            print(f"{kmh:5g} {name:>10} " + " ".join(f"{x:>16}" for x in cells))
    print(f"\n{time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
