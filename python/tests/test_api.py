"""The API: configurations and their errors, runs against the command line, frames, grids,
reproduce, the model, QP samples, the ephemeris, Ctrl-C and the released interpreter."""

import json
import os
import signal
import sys
import threading
import time

import numpy as np
import pandas as pd
import pytest

import geokeep

# Figures of summary.json that are wall-clock measurements, not results.
TIMINGS = ("wall_time_s",)


def results_only(value):
    """A summary without its wall-clock figures (`wall_time_s`, `*_us`)."""
    if isinstance(value, dict):
        return {
            k: results_only(v)
            for k, v in value.items()
            if k not in TIMINGS and not k.endswith("_us")
        }
    if isinstance(value, list):
        return [results_only(v) for v in value]
    return value


def test_config_is_the_resolved_scenario_with_overrides():
    paper = geokeep.config()
    assert paper["scenario"]["name"] == "paper"
    assert paper["controller"]["kind"] == "qp-mpc"
    c = geokeep.config("efficient", {"controller.qp_mpc.horizon": 20,
                                     "quantizer": {"kind": "sigma-delta"}})
    assert c["scenario"]["name"] == "efficient"
    assert c["controller"]["qp_mpc"]["horizon"] == 20
    assert c["quantizer"]["kind"] == "sigma-delta"
    # A nested override leaves the rest of its table as it was.
    assert c["quantizer"]["pwm"] == paper["quantizer"]["pwm"]
    # The dict goes back in as a configuration, unchanged.
    assert geokeep._checked(c).hash() == geokeep._checked(None, "efficient", {
        "controller.qp_mpc.horizon": 20, "quantizer.kind": "sigma-delta"}).hash()


def test_a_config_is_a_dict_toml_text_or_a_path(tmp_path):
    text = '[scenario]\nname = "paper"\n[controller.qp_mpc]\nhorizon = 12\n'
    path = tmp_path / "c.toml"
    path.write_text(text)
    hashes = {
        geokeep._checked(text).hash(),
        geokeep._checked(path).hash(),
        geokeep._checked(str(path)).hash(),
        geokeep._checked({"controller": {"qp_mpc": {"horizon": 12}}}).hash(),
    }
    assert len(hashes) == 1
    with pytest.raises(FileNotFoundError, match="nope.toml"):
        geokeep._checked("nope.toml")
    # A configuration on top of a named scenario; a different scenario in it is an error.
    assert geokeep._checked({"controller": {"qp_mpc": {"horizon": 12}}}, "efficient").hash() \
        == geokeep._checked(None, "efficient", {"controller.qp_mpc.horizon": 12}).hash()
    with pytest.raises(geokeep.ConfigError) as e:
        geokeep.run(text, scenario="efficient", days=1)
    assert (e.value.field, e.value.value) == ("scenario.name", '"paper"')


@pytest.mark.parametrize(
    "overrides, field, value, words",
    [
        ({"controller.qp_mpc.horizon": -3}, "controller.qp_mpc.horizon", "-3", "expected usize"),
        ({"controller.qp_mpc.horizonx": 3}, "controller.qp_mpc.horizonx", "3", "unknown field"),
        ({"spacecraft.mass_kg": -1.0}, "spacecraft.mass_kg", "-1", "must be > 0"),
        ({"spacecraft.mass_kg": float("nan")}, "spacecraft.mass_kg", "NaN", "finite"),
        ({"quantizer.kind": "pwn"}, "quantizer.kind", '"pwn"', "pwm"),
        ({"scenario.epoch_utc": "yesterday"}, "scenario.epoch_utc", '"yesterday"', "UTC"),
        ({"spacecraft.mass_kg.x": 1.0}, "spacecraft.mass_kg.x", None, "not a table"),
    ],
)
def test_config_errors_name_the_field_and_the_value(overrides, field, value, words):
    with pytest.raises(geokeep.ConfigError) as e:
        geokeep.config("paper", overrides)
    assert e.value.field == field
    if value is not None:
        assert e.value.value is not None and e.value.value.lower().startswith(value.lower())
    assert words in str(e.value)
    assert isinstance(e.value, ValueError)


def test_other_config_errors():
    with pytest.raises(geokeep.ConfigError) as e:
        geokeep.config("nope")
    assert (e.value.field, e.value.value) == ("scenario.name", '"nope"')
    with pytest.raises(geokeep.ConfigError) as e:
        geokeep.run("[controller\nkind = 1", days=1)
    assert e.value.field is None and "<string>" in str(e.value)
    with pytest.raises(geokeep.ConfigError) as e:
        geokeep.config("paper", {"spacecraft.mass_kg": object()})
    assert e.value.field == "spacecraft.mass_kg"
    with pytest.raises(geokeep.ConfigError) as e:
        geokeep.run(scenario="paper", days=1, controller="pid")
    assert e.value.field == "controller.kind"
    with pytest.raises(ValueError, match="days = -1"):
        geokeep.run(days=-1)
    with pytest.raises(ValueError, match="must not exceed days"):
        geokeep.run(days=1, scored_days=2)
    with pytest.raises(geokeep.GeokeepError, match="fleet"):
        geokeep.run(scenario="colocation", days=1)


def test_run_equals_the_command_line(cli, tmp_path):
    """30 days of `paper`: the same summary but for its wall-clock figures, and byte-identical
    firings.csv and timeseries.csv."""
    cli("run", "--scenario", "paper", "--days", 30, "--out", tmp_path / "cli")
    run = geokeep.run(scenario="paper", days=30, out=tmp_path / "py", progress=False)
    for name in ("firings.csv", "timeseries.csv", "config.toml"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert results_only(run.summary) == results_only(cli_summary)
    assert json.loads((tmp_path / "py" / "summary.json").read_text()) == run.summary
    assert (tmp_path / "py" / "report.md").is_file()
    # The frames are the files.
    pd.testing.assert_frame_equal(run.firings, pd.read_csv(tmp_path / "cli" / "firings.csv"))
    pd.testing.assert_frame_equal(run.timeseries, pd.read_csv(tmp_path / "cli" / "timeseries.csv"))
    assert len(run.timeseries) == 30 * 24


def test_frames_are_dicts_of_arrays_without_pandas(monkeypatch):
    run = geokeep.run(scenario="paper", days=1, progress=False)
    with_pandas = run.firings
    monkeypatch.setitem(sys.modules, "pandas", None)
    bare = geokeep.Run(run._native)
    f = bare.firings
    assert isinstance(f, dict) and list(f) == list(with_pandas.columns)
    np.testing.assert_array_equal(f["t_on_s"], with_pandas["t_on_s"].to_numpy())
    ts = bare.timeseries
    assert ts["t_s"].shape == (24,) and ts["status"].dtype.kind == "U"


def test_kinds_and_repr():
    run = geokeep.run(scenario="paper", days=1, controller="lqr", quantizer="continuous",
                      progress=False)
    assert (run.summary["controller"], run.summary["quantizer"]) == ("lqr", "continuous")
    assert "lqr + continuous" in repr(run)
    assert run.config["controller"]["kind"] == "lqr"
    n = geokeep.names()
    assert "milp-mpc" in n["controllers"] and "sigma-delta" in n["quantizers"]


def test_model_equals_the_export(cli, tmp_path):
    cli("model", "export", "--scenario", "paper", "--out", tmp_path / "m.json")
    exported = json.loads((tmp_path / "m.json").read_text())
    m = geokeep.model()
    assert set(m) == set(exported)
    for key in ("A_d", "B_d", "Q", "R", "P", "K_lqr"):
        assert isinstance(m[key], np.ndarray)
        np.testing.assert_array_equal(m[key], np.array(exported[key]))
    assert m["A_d"].shape == (len(m["state_names"]), len(m["state_names"]))
    assert m["dt_s"] == exported["dt_s"]


def test_ephemeris_equals_the_command(cli):
    printed = json.loads(cli("ephemeris", "--epoch", "2017-03-20T10:29:00Z"))
    e = geokeep.ephemeris("2017-03-20T10:29:00Z")
    np.testing.assert_array_equal(e["sun_m"], printed["sun_m"])
    np.testing.assert_array_equal(e["earth"]["precession_nutation_matrix"],
                                  printed["earth"]["precession_nutation_matrix"])
    assert e["earth"]["precession_matrix"].shape == (3, 3)
    with pytest.raises(ValueError, match="epoch"):
        geokeep.ephemeris("next tuesday")


def test_qp_samples_equal_the_command(cli, tmp_path):
    cli("qp-sample", "--scenario", "paper", "--count", 3, "--out", tmp_path)
    qps = geokeep.qp_samples(count=3)
    assert len(qps) == 3
    for k, qp in enumerate(qps):
        written = json.loads((tmp_path / f"qp_{k:04}.json").read_text())
        np.testing.assert_array_equal(qp["H"], np.array(written["H"]))
        np.testing.assert_array_equal(qp["x_opt"], np.array(written["x_opt"]))
        assert qp["H"].shape[0] == qp["H"].shape[1] == qp["f"].shape[0]
    with pytest.raises(ValueError, match="qp-mpc"):
        geokeep.qp_samples(count=1, controller="lqr")


SPEC = {
    "name": "py-grid",
    "days": 1,
    "scored_days": 1,
    "axes": {"quantizer.kind": ["continuous", "pwm"]},
}


def test_grid_returns_grid_csv_and_resumes(tmp_path):
    out = tmp_path / "g"
    df = geokeep.grid(SPEC, out, jobs=2, progress=False)
    assert list(df["quantizer.kind"]) == ["continuous", "pwm"]
    assert (out / "grid.csv").is_file() and (out / "report.md").is_file()
    finished = {p: p.stat().st_mtime_ns for p in out.glob("cells/*/summary.json")}
    assert len(finished) == 2
    # A second call finds both cells finished and runs nothing.
    again = geokeep.grid(SPEC, out, progress=False)
    pd.testing.assert_frame_equal(df, again)
    assert {p: p.stat().st_mtime_ns for p in out.glob("cells/*/summary.json")} == finished
    with pytest.raises(geokeep.ConfigError, match="controller.qp_mpc.horizon"):
        geokeep.grid({"name": "x", "days": 1, "axes": {"controller.qp_mpc.horizon": [-1]}},
                     tmp_path / "bad", progress=False)


def test_reproduce_writes_its_report(tmp_path):
    rep = geokeep.reproduce(tmp_path, cases=["continuous", "pwm"], days=1, jobs=2,
                            progress=False)
    assert set(rep) == {"continuous", "pwm"}
    assert rep.report.is_file() and rep["pwm"]["quantizer"] == "pwm"
    assert (tmp_path / "pwm" / "firings.csv").is_file()
    with pytest.raises(geokeep.ConfigError, match="nope"):
        geokeep.reproduce(tmp_path / "x", cases=["nope"], days=1)


def _interrupt_after(seconds):
    timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    return timer


def test_ctrl_c_stops_a_run():
    started = time.monotonic()
    _interrupt_after(0.5)
    with pytest.raises(KeyboardInterrupt):
        geokeep.run(scenario="paper", days=425, progress=False)
    # A year takes several seconds; the stop comes within a few control periods.
    assert time.monotonic() - started < 2.5


def test_ctrl_c_leaves_a_grid_resumable(tmp_path):
    spec = dict(SPEC, days=200, scored_days=1)
    _interrupt_after(0.5)
    with pytest.raises(KeyboardInterrupt):
        geokeep.grid(spec, tmp_path, jobs=2, progress=False)
    # The interrupted cells are missing (not failed): the next run runs them.
    assert not list(tmp_path.glob("cells/*/error.txt"))
    assert not list(tmp_path.glob("cells/*/summary.json"))


def test_the_interpreter_is_released_while_rust_works():
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    try:
        started = time.monotonic()
        geokeep.run(scenario="paper", days=20, progress=False)
        during = [x for x in ticks if x > started]
    finally:
        stop.set()
        t.join()
    # The other thread ran all along (a held interpreter would starve it).
    assert len(during) > 20


def test_progress_uses_tqdm(capsys):
    pytest.importorskip("tqdm")
    geokeep.run(scenario="paper", days=3, progress=True)
    assert "run" in capsys.readouterr().err
