"""What a sweep costs from Python above the Rust cost: the same 200-rpm × 6-gear sweep of
the A4 as the Rust benchmark `heavy/sweep_200rpm_x_6gears` (crates/wheelspeed/benches/
response.rs), timed here through `wheelspeed.Car.sweep`.

Run against a release wheel, beside the Rust figure:

    pip install crates/python            # release build
    python crates/python/bench/sweep_overhead.py
    cargo bench -p wheelspeed --bench response -- sweep_200rpm

The difference per point is the binding's cost: the argument conversion, one dict of numpy
arrays for the whole sweep (no per-point Python objects) and the result class.
"""

import statistics
import time

import numpy as np

import wheelspeed

REPEATS = 20


def main() -> None:
    car = wheelspeed.Car.preset("a4-tdi-quattro")
    gears = list(range(1, 7))
    rpms = 1000.0 + 15.0 * np.arange(200)
    points = len(gears) * len(rpms)
    car.sweep(gears, rpms)  # warm-up: the thread pool, the caches
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        car.sweep(gears, rpms)
        times.append(time.perf_counter() - start)
    median = statistics.median(times)
    print(f"sweep 200 rpm x 6 gears from Python: median {median * 1e3:.2f} ms over {REPEATS} runs, "
          f"{median / points * 1e6:.2f} us per point ({points} points)")


if __name__ == "__main__":
    main()
