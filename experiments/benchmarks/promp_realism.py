"""Realism check of ProMP settings on Franka-like joint trajectories (a benchmark, not a test).

Synthetic demonstrations resemble what a scripted IK demonstrator records on the Panda: 7 joint
trajectories of 1-2 s from a start near the home pose through one via-point ("above the object")
to a goal (up to 0.6 rad per joint to the via-point, 0.3 rad more to the goal), with
per-demonstration jitter of the via-point and goal (0.02 rad) and of the duration (+-15 %),
sampled at 100 Hz or 500 Hz. Two timing laws: "smooth"
(minimum-jerk from rest to rest on each leg) and "kinked" (constant joint velocity on each leg,
i.e. velocity jumps at start, via-point and goal: the worst case for smooth basis functions).
The gripper (hand primitive, metres) closes 0.08 -> 0 within a 0.5 s primitive, as a 0.3 s
minimum-jerk "ramp" or as a "step" command.

For each setting it reports the RMSE and maximum error of the ProMP mean against the mean of the
demonstrations (on a common phase grid), and the peak joint speed of the mean conditioned on a
start 0.05 rad away from the demonstrated starts (a large transient means conditioning jerks).

Run: ``python -m experiments.benchmarks.promp_realism``.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray

from primitives.promp import ProMP

PANDA_HOME = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def _min_jerk(s: NDArray[np.float64]) -> NDArray[np.float64]:
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def arm_demos(
    rng: np.random.Generator, n_demos: int, rate_hz: float, timing: str
) -> tuple[list[NDArray[np.float64]], list[float]]:
    """Demonstrations start -> via -> goal of 7 joints; see the module docstring."""
    via = PANDA_HOME + rng.uniform(-0.6, 0.6, 7)
    goal = via + rng.uniform(-0.3, 0.3, 7)
    nominal_s = rng.uniform(1.0, 2.0)
    trajectories, durations = [], []
    for _ in range(n_demos):
        duration_s = nominal_s * rng.uniform(0.85, 1.15)
        n_steps = int(round(duration_s * rate_hz)) + 1
        t = np.linspace(0.0, 1.0, n_steps)
        points = [
            PANDA_HOME + 0.005 * rng.standard_normal(7),
            via + 0.02 * rng.standard_normal(7),
            goal + 0.02 * rng.standard_normal(7),
        ]
        split = 0.55
        leg = np.where(t < split, t / split, (t - split) / (1 - split))
        law = _min_jerk(leg) if timing == "smooth" else leg
        first = points[0] + (points[1] - points[0]) * law[:, None]
        second = points[1] + (points[2] - points[1]) * law[:, None]
        trajectories.append(np.where((t < split)[:, None], first, second))
        durations.append((n_steps - 1) / rate_hz)
    return trajectories, durations


def gripper_demos(
    rng: np.random.Generator, n_demos: int, rate_hz: float, timing: str
) -> tuple[list[NDArray[np.float64]], list[float]]:
    """Gripper closing 0.08 -> ~0 m in ~0.5 s, as a minimum-jerk ramp or a step command."""
    trajectories, durations = [], []
    for _ in range(n_demos):
        duration_s = 0.5 * rng.uniform(0.9, 1.1)
        n_steps = int(round(duration_s * rate_hz)) + 1
        t = np.linspace(0.0, 1.0, n_steps)
        closed = 0.002 * rng.random()
        if timing == "ramp":
            law = _min_jerk(np.clip(t / 0.6, 0.0, 1.0))
        else:
            law = (t > 0.05).astype(float)
        trajectories.append((0.08 + (closed - 0.08) * law)[:, None])
        durations.append((n_steps - 1) / rate_hz)
    return trajectories, durations


def demo_mean(trajectories: list[NDArray[np.float64]], grid: NDArray[np.float64]) -> NDArray:
    """Mean of the demonstrations linearly interpolated onto the phase grid."""
    resampled = [
        np.column_stack(
            [np.interp(grid, np.linspace(0, 1, len(y)), y[:, d]) for d in range(y.shape[1])]
        )
        for y in trajectories
    ]
    return np.mean(resampled, axis=0)


def evaluate(
    trajectories: list[NDArray[np.float64]],
    durations: list[float],
    n_basis: int,
    ridge: float,
    width_factor: float,
    cov_reg: float,
    start_offset: float,
) -> dict[str, float]:
    """Fit one ProMP and measure it; see the module docstring."""
    promp = ProMP.fit(
        trajectories,
        durations,
        n_basis=n_basis,
        ridge=ridge,
        cov_reg=cov_reg,
        width_factor=width_factor,
    )
    grid = np.linspace(0.0, 1.0, 1001)
    error = promp.mean_position(grid) - demo_mean(trajectories, grid)
    start = np.mean([y[0] for y in trajectories], axis=0) + start_offset
    conditioned = promp.condition_on_start(start)
    speed = np.abs(conditioned.mean_velocity(grid)).max()
    return {
        "rmse": float(np.sqrt(np.mean(error**2))),
        "max_error": float(np.abs(error).max()),
        "end_error": float(np.abs(error[-1]).max()),
        "demo_peak_speed": float(np.abs(promp.mean_velocity(grid)).max()),
        "conditioned_peak_speed": float(speed),
    }


def sweep(seed: int = 0, n_demos: int = 20) -> Iterator[dict[str, object]]:
    """All settings of the grid, averaged over 5 random primitives per signal."""
    signals = [
        ("arm", timing, rate) for timing in ("smooth", "kinked") for rate in (100.0, 500.0)
    ] + [("hand", timing, 500.0) for timing in ("ramp", "step")]
    for kind, timing, rate in signals:
        rng = np.random.default_rng(seed)
        datasets = [
            (arm_demos if kind == "arm" else gripper_demos)(rng, n_demos, rate, timing)
            for _ in range(5)
        ]
        offset = 0.05 if kind == "arm" else 0.005
        for n_basis, ridge, width in itertools.product(
            (10, 15, 20, 25, 30, 40), (1e-8, 1e-4), (0.5, 1.0, 1.5)
        ):
            rows = [evaluate(t, d, n_basis, ridge, width, 1e-8, offset) for t, d in datasets]
            yield {
                "kind": kind,
                "timing": timing,
                "rate_hz": rate,
                "n_basis": n_basis,
                "ridge": ridge,
                "width_factor": width,
                **{key: max(r[key] for r in rows) for key in rows[0]},
            }


def main() -> None:
    """Print the sweep as a table (worst case over the 5 primitives of each signal)."""
    print(
        "kind timing rate_hz n_basis ridge width | rmse max_error end_error "
        "demo_peak_speed conditioned_peak_speed"
    )
    for row in sweep():
        print(
            f"{row['kind']} {row['timing']} {row['rate_hz']:.0f} {row['n_basis']} "
            f"{row['ridge']:.0e} {row['width_factor']} | {row['rmse']:.2e} "
            f"{row['max_error']:.2e} {row['end_error']:.2e} {row['demo_peak_speed']:.2f} "
            f"{row['conditioned_peak_speed']:.2f}"
        )


if __name__ == "__main__":
    main()
