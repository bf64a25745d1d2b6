"""Controllers and quantizers written in Python inside the Rust closed loop."""

import json
import math
import subprocess

import numpy as np
import pandas as pd
import pytest

import geokeep


class PythonLqr:
    """The saturated LQR of controllers/src/lqr.rs: u = clip(−K x, 0, f_max)."""

    name = "python-lqr"

    def __init__(self, config=None):
        m = geokeep.model(config)
        self.k = m["K_lqr"]
        self.f_max = m["f_max_n"]
        self.inits = 0

    def init(self, ctx):
        self.inits += 1

    def step(self, ctx):
        return np.clip(-(self.k @ ctx.x), 0.0, self.f_max)


class CentredPulse:
    """examples/custom_quantizer.rs in Python: one pulse of f_max per thruster, centred in the
    period, as long as the commanded impulse needs, at the commanded angle. The arithmetic is
    the Rust example's, on Python floats (`math` is the C library's, as Rust's f64 is)."""

    name = "centred-pulse"

    def quantize(self, u, ctx):
        u = u.tolist()
        f_max, dt = ctx.f_max, ctx.dt
        mid = ctx.t0 + 0.5 * dt
        firings, limited = [], 0
        for i in range(4):
            s, c = u[2 * i], u[2 * i + 1]
            magnitude = math.sqrt(s * s + c * c)
            limited += magnitude > f_max
            on = min(magnitude, f_max) / f_max * dt
            if on > 0.0:
                firings.append((i, mid - 0.5 * on, mid + 0.5 * on, math.atan2(s, c), f_max))
        return firings, {"magnitude_limited": limited}


def test_a_python_lqr_equals_the_rust_lqr_over_two_days():
    rust = geokeep.run(scenario="paper", days=2, controller="lqr", progress=False)
    lqr = PythonLqr()
    py = geokeep.run(scenario="paper", days=2, controller=lqr, progress=False)
    assert lqr.inits == 1
    assert py.summary["controller"] == "python-lqr"
    a, b = rust.firings, py.firings
    assert len(a) == len(b) > 0
    assert (a["thruster"] == b["thruster"]).all()
    for col in ("t_on_s", "t_off_s", "gamma_deg"):
        np.testing.assert_allclose(b[col], a[col], rtol=0, atol=1e-9)
    np.testing.assert_allclose(py.timeseries["u1_cos_N"], rust.timeseries["u1_cos_N"],
                               rtol=1e-9, atol=1e-15)
    dv = [r.summary["delta_v_m_s"]["total"] for r in (rust, py)]
    assert dv[1] == pytest.approx(dv[0], rel=1e-9)


def test_the_centred_quantizer_equals_the_rust_example(custom_quantizer_example, tmp_path):
    subprocess.run([str(custom_quantizer_example), "2", str(tmp_path / "rust")], check=True,
                   capture_output=True)
    py = geokeep.run(scenario="paper", days=2, quantizer=CentredPulse(), progress=False,
                     out=tmp_path / "py")
    rust = pd.read_csv(tmp_path / "rust" / "firings.csv")
    mine = pd.read_csv(tmp_path / "py" / "firings.csv")
    assert len(rust) == len(mine) > 0
    assert (rust["thruster"] == mine["thruster"]).all()
    for col in ("t_on_s", "t_off_s"):
        assert np.max(np.abs(mine[col] - rust[col])) <= 1e-12
    # The same arithmetic gives the same file, to the byte.
    assert (tmp_path / "py" / "firings.csv").read_bytes() == \
        (tmp_path / "rust" / "firings.csv").read_bytes()
    assert py.summary["quantizer"] == "centred-pulse"
    assert py.summary["quantizer_stats"]["magnitude_limited"] == \
        json.loads((tmp_path / "rust" / "summary.json").read_text())["quantizer_stats"][
            "magnitude_limited"]


def test_the_step_context_holds_the_rust_fields():
    seen = []

    class Probe:
        horizon = 15

        def step(self, ctx):
            seen.append((ctx.t, ctx.period, ctx.dt, ctx.x.copy(), ctx.forcing.shape,
                         ctx.operations, ctx.keep_out))
            return np.zeros(8)

    run = geokeep.run(scenario="paper", days=1, controller=Probe(), progress=False)
    assert run.summary["controller"] == "Probe"
    assert len(seen) == 24
    t, period, dt, x, forcing, operations, keep_out = seen[3]
    assert (t, period, dt) == (3 * 3600.0, 3, 3600.0)
    assert x.shape == (21,) and np.all(np.isfinite(x))
    assert forcing[0] >= 15 and forcing[1] == 21
    assert operations is None and keep_out is None
    # With thruster operations the rules come along.
    ops = []

    class OpsProbe:
        def step(self, ctx):
            ops.append(ctx.operations)
            return np.zeros(8)

    geokeep.run(scenario="paper", days=1, controller=OpsProbe(), progress=False,
                config={"operations": {"eclipse": "forbidden", "rated_ignitions": 14000.0}})
    assert ops[0]["usable"].shape[1] == 4 and ops[0]["on"] == [False] * 4


def test_a_python_exception_surfaces_as_itself_with_its_period():
    class Fails:
        def step(self, ctx):
            if ctx.period == 5:
                raise ZeroDivisionError("five")
            return np.zeros(8)

    with pytest.raises(ZeroDivisionError, match="five") as e:
        geokeep.run(scenario="paper", days=1, controller=Fails(), progress=False)
    assert e.value.geokeep_period == 5
    assert any("control period 5" in n for n in getattr(e.value, "__notes__", ["control period 5"]))

    class BadFirings:
        def quantize(self, u, ctx):
            return [(0, ctx.t0 - 1.0, ctx.t0 + 1.0, 0.0)]

    with pytest.raises(ValueError, match="outside the period") as e:
        geokeep.run(scenario="paper", days=1, quantizer=BadFirings(), progress=False)
    assert e.value.geokeep_period == 0

    class WrongSize:
        def step(self, ctx):
            return np.zeros(3)

    with pytest.raises(ValueError, match="has 3 values"):
        geokeep.run(scenario="paper", days=1, controller=WrongSize(), progress=False)


def test_roles_are_checked_before_the_run():
    with pytest.raises(TypeError, match="step"):
        geokeep.run(scenario="paper", days=1, controller=object())
    with pytest.raises(TypeError, match="quantize"):
        geokeep.run(scenario="paper", days=1, quantizer=CentredPulse)  # the class has no self

    class LongHorizon:
        horizon = 500

        def step(self, ctx):
            return np.zeros(8)

    with pytest.raises(geokeep.GeokeepError, match="forecast of 500 steps"):
        geokeep.run(scenario="paper", days=1, controller=LongHorizon(), progress=False)
    # A plan made on the ground builds its roles from the configuration, each plan afresh.
    with pytest.raises(geokeep.GeokeepError, match="supplied one cannot be used"):
        geokeep.run(scenario="ground-weekly", days=1, quantizer=CentredPulse(), progress=False)


def test_a_quantizer_may_answer_with_dicts_and_init():
    class Dicts:
        def init(self, ctx):
            self.f_max = ctx.f_max
            self.gamma = ctx.gamma_nominal

        def quantize(self, u, ctx):
            return [{"thruster": 0, "t_on": ctx.t0, "t_off": ctx.t0 + 10.0, "gamma": self.gamma[0]}]

    run = geokeep.run(scenario="paper", days=1, quantizer=Dicts(), progress=False)
    f = run.firings
    assert len(f) == 24 and (f["thruster"] == 1).all()
    np.testing.assert_allclose(f["t_off_s"] - f["t_on_s"], 10.0)
    assert (f["thrust_N"] == run.config["spacecraft"]["f_max_n"]).all()


def test_the_example_compares_three_quantizers(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    import runpy

    from conftest import ROOT

    monkeypatch.chdir(tmp_path)
    runpy.run_path(str(ROOT / "examples" / "python" / "quantizers.py"), run_name="__main__")
    assert (tmp_path / "quantizers.png").stat().st_size > 10_000


def test_a_strided_array_is_read_as_it_is():
    class Strided:
        def step(self, ctx):
            return np.zeros(16)[::2]

    run = geokeep.run(scenario="paper", days=1, controller=Strided(), progress=False)
    assert run.summary["delta_v_m_s"]["total"] == 0.0
