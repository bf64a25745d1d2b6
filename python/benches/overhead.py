"""The overhead per control period of a controller and a quantizer written in Python
(docs/python.md §5).

Times every call the closed loop makes of a Python role, as it makes it (the interpreter
attached, the context built, the method called, its answer read and checked), on the paper's
horizon:

- ``bridge``: roles that do nothing (``step`` returns zeros, ``quantize`` no firing): the cost
  of crossing into Python and back, which is the overhead a Python role adds;
- ``lqr`` and ``centred-pulse``: the Python LQR and centred quantizer of python/tests, their
  NumPy arithmetic included.

Then a year of each in closed loop against the same law in Rust, in turn: the difference per
period is the whole price of writing the role in Python.

    python python/benches/overhead.py [--periods 20000] [--repeats 5] [--year-days 425]
"""

import argparse
import pathlib
import statistics
import subprocess
import sys
import time

import numpy as np

import geokeep
from geokeep import _geokeep

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python" / "tests"))
from test_roles import CentredPulse, PythonLqr  # noqa: E402


class NoController:
    def step(self, ctx):
        return np.zeros(8)


class NoQuantizer:
    def quantize(self, plan, ctx):
        return []


def per_call(periods, repeats, **role):
    medians = []
    for _ in range(repeats):
        times = _geokeep.bench_roles(periods=periods, **role)
        medians.append(statistics.median(times[100:]))
    return statistics.median(medians) / 1e3, min(medians) / 1e3


def timed(f):
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def year(days, **kw):
    return timed(lambda: geokeep.run(scenario="paper", days=days, progress=False, **kw))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--periods", type=int, default=20_000)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--year-days", type=float, default=425.0)
    a = p.parse_args()
    print(f"per call, median of {a.repeats} medians of {a.periods} calls (µs):")
    for name, role in [
        ("bridge controller", {"controller": NoController()}),
        ("bridge quantizer", {"quantizer": NoQuantizer()}),
        ("Python LQR step", {"controller": PythonLqr()}),
        ("Python centred quantize", {"quantizer": CentredPulse()}),
    ]:
        med, best = per_call(a.periods, a.repeats, **role)
        print(f"  {name:<24} {med:7.2f}  (best {best:.2f})")
    periods = int(round(a.year_days * 24))
    print(f"closed loop, {a.year_days:g} days ({periods} periods), {a.repeats} pairs in turn (s):")
    example = ROOT / "target" / "release" / "examples" / "custom_quantizer"
    pairs = [("LQR", lambda: year(a.year_days, controller="lqr"),
              lambda: year(a.year_days, controller=PythonLqr()))]
    if example.is_file():
        # The Rust centred pulse is examples/custom_quantizer.rs, run as its own process.
        days = str(a.year_days)
        pairs.append(("centred quantizer",
                      lambda: timed(lambda: subprocess.run([str(example), days], check=True,
                                                           capture_output=True)),
                      lambda: year(a.year_days, quantizer=CentredPulse())))
    for label, rust, python in pairs:
        r, py = [], []
        for _ in range(a.repeats):
            r.append(rust())
            py.append(python())
        mr, mp = statistics.median(r), statistics.median(py)
        print(f"  {label:<18} Rust {mr:6.2f}  Python {mp:6.2f}  "
              f"difference {1e6 * (mp - mr) / periods:6.1f} µs/period")

if __name__ == "__main__":
    main()
