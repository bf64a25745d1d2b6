"""geokeep from Python: runs, grids and models as NumPy and pandas, and controllers or quantizers
written in Python inside the Rust closed loop (docs/python.md).

One function per command of the command line, on the same code::

    import geokeep
    run = geokeep.run(scenario="paper", days=30)
    run.summary["metrics"]["delta_v_m_s"]["total_per_year"]
    run.firings            # a pandas DataFrame (dicts of NumPy arrays without pandas)
    run.write("out/paper-30d")

SI units throughout, as in the files; angles in radians except where a field says degrees.
"""

from __future__ import annotations

import csv
import io
import json
import os
import pathlib
from typing import TYPE_CHECKING, Any, Mapping, Optional, Protocol, Sequence, Union

from . import _geokeep
from ._errors import ConfigError, GeokeepError

__all__ = [
    "ConfigError",
    "Controller",
    "GeokeepError",
    "Quantizer",
    "QuantizerContext",
    "Reproduction",
    "Run",
    "StepContext",
    "config",
    "ephemeris",
    "grid",
    "model",
    "names",
    "qp_samples",
    "reproduce",
    "run",
]

if TYPE_CHECKING:
    import numpy as np

# NumPy is imported where arrays are made, so that `import geokeep` stays quick.

__version__ = _geokeep.__version__

#: The context a Python controller's ``step`` and ``init`` receive: ``t`` (s), ``dt`` (s),
#: ``period``, ``x`` (n,), ``forcing`` (steps, n), ``operations`` (dict or None) and
#: ``keep_out`` ((steps, 10) or None).
StepContext = _geokeep.StepContext
#: The context a Python quantizer's ``quantize`` and ``init`` receive: ``t0`` (s), ``dt`` (s),
#: ``period``, ``f_max`` (N) and ``gamma_nominal`` (4,) (rad).
QuantizerContext = _geokeep.QuantizerContext

ConfigLike = Union[None, Mapping[str, Any], str, "os.PathLike[str]", "_geokeep.Config"]


class Controller(Protocol):
    """What a Python controller implements (``init``, ``name`` and ``horizon`` are optional).

    ``step`` returns the 8 inputs ``u = [sin γ_i f_i, cos γ_i f_i]`` of thrusters 0–3 (N),
    held over the period (eq. 7).
    """

    def step(self, ctx: StepContext) -> np.ndarray: ...


class Quantizer(Protocol):
    """What a Python quantizer implements (``init`` and ``name`` are optional).

    ``quantize`` returns the period's firings: rows ``(thruster, t_on, t_off, gamma[,
    thrust])`` with ``t0 ≤ t_on ≤ t_off ≤ t0 + dt`` (s) and ``gamma`` the gimbal angle (rad),
    or dicts with those keys, or a DataFrame; optionally as ``(firings, stats)`` with ``stats`` a
    dict of ``magnitude_limited``, ``overflowed``, ``below_min_on_time``, ``fallback``.
    """

    def quantize(self, plan: np.ndarray, ctx: QuantizerContext) -> Sequence[Sequence[float]]: ...


def names() -> dict:
    """The built-in scenarios and the registered controller and quantizer kinds."""
    scenarios, controllers, quantizers = _geokeep.names()
    return {"scenarios": scenarios, "controllers": controllers, "quantizers": quantizers}


def _source(cfg) -> tuple:
    """(source, origin) of a configuration given as a dict, TOML text or a path."""
    if isinstance(cfg, Mapping):
        return dict(cfg), "<dict>"
    if isinstance(cfg, os.PathLike):
        path = pathlib.Path(cfg)
        return path.read_text(), str(path)
    if isinstance(cfg, str):
        looks_like_path = "\n" not in cfg and "=" not in cfg and "[" not in cfg
        if looks_like_path:
            path = pathlib.Path(cfg)
            if not path.is_file():
                raise FileNotFoundError(f"configuration file {cfg!r} does not exist")
            return path.read_text(), str(path)
        return cfg, "<string>"
    raise TypeError(
        f"a configuration is a dict, TOML text or a path, not {type(cfg).__name__}"
    )


def _checked(cfg: ConfigLike = None, scenario: Optional[str] = None, overrides=None):
    """The checked native configuration of ``cfg`` with ``overrides`` (dotted paths)."""
    if isinstance(cfg, _geokeep.Config):
        if scenario is not None:
            raise ValueError("give config or scenario, not both")
        if not overrides:
            return cfg
        cfg = json.loads(cfg.to_json())
    if cfg is None:
        return _geokeep.resolve_config(None, "<scenario>", scenario, overrides)
    source, origin = _source(cfg)
    return _geokeep.resolve_config(source, origin, scenario, overrides)


def config(scenario: str = "paper", overrides: Optional[Mapping[str, Any]] = None) -> dict:
    """The resolved configuration of a built-in scenario with ``overrides`` written over it.

    ``overrides`` maps dotted paths (``{"controller.qp_mpc.horizon": 20}``) or nested dicts to
    values. The result goes through the command line's validation; an error raises
    :class:`ConfigError` with the dotted ``field`` and the ``value``. The dict returned can be
    changed and given to :func:`run` as its ``config``.
    """
    return json.loads(_checked(None, scenario, overrides).to_json())


class _Progress:
    """A tqdm bar of per-mille steps, when tqdm is installed and progress is wanted."""

    def __init__(self, enabled: bool, desc: str):
        self.bar = None
        if enabled:
            try:
                from tqdm.auto import tqdm
            except ImportError:
                return
            self.bar = tqdm(total=1000, desc=desc, leave=False,
                            bar_format="{desc} {percentage:3.0f}%|{bar}| {elapsed}<{remaining}")

    def callback(self):
        if self.bar is None:
            return None

        def update(fraction: float) -> None:
            n = int(fraction * 1000)
            if n != self.bar.n:
                self.bar.n = n
                self.bar.refresh()

        return update

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.close()
        return False


def _columns(data: bytes) -> dict:
    """A CSV's columns as NumPy arrays (numbers as float64, the rest as str)."""
    import numpy as np

    rows = list(csv.reader(io.StringIO(data.decode("utf-8"))))
    header, body = rows[0], rows[1:]
    out = {}
    for j, name in enumerate(header):
        col = [r[j] for r in body]
        try:
            out[name] = np.array([float(v) if v != "" else np.nan for v in col], dtype=float)
        except ValueError:
            out[name] = np.array(col, dtype=str)
    return out


def _frame(data: bytes):
    """A CSV as a pandas DataFrame, or a dict of NumPy arrays when pandas is absent."""
    try:
        import pandas as pd
    except ImportError:
        return _columns(data)
    return pd.read_csv(io.BytesIO(data))


def _arrays(value):
    """JSON with every rectangular list of numbers turned into a NumPy array."""
    import numpy as np

    if isinstance(value, dict):
        return {k: _arrays(v) for k, v in value.items()}
    if isinstance(value, list):
        if value and all(isinstance(v, (int, float, list)) and not isinstance(v, bool) for v in value):
            try:
                arr = np.array(value, dtype=float)
            except ValueError:
                arr = None
            if arr is not None and arr.dtype != object:
                return arr
        return [_arrays(v) for v in value]
    return value


class Run:
    """A finished closed-loop run: ``summary`` (``summary.json`` as a dict), ``timeseries`` and
    ``firings`` (DataFrames, or dicts of NumPy arrays without pandas), ``write(out)``."""

    def __init__(self, native):
        self._native = native
        self.summary: dict = json.loads(native.summary_json())
        self._timeseries = None
        self._firings = None

    @property
    def timeseries(self):
        """One row per control period, the columns of ``timeseries.csv``."""
        if self._timeseries is None:
            self._timeseries = _frame(self._native.timeseries_csv())
        return self._timeseries

    @property
    def firings(self):
        """Every on-interval, the columns of ``firings.csv``."""
        if self._firings is None:
            self._firings = _frame(self._native.firings_csv())
        return self._firings

    @property
    def config(self) -> dict:
        """The run's resolved configuration."""
        return json.loads(self._native.config().to_json())

    def write(self, out) -> pathlib.Path:
        """Writes the run's files and report into ``out``, as ``geokeep run --out`` does."""
        out = pathlib.Path(out)
        self._native.write(str(out))
        return out

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"<Run {s['controller']} + {s['quantizer']}, {s['days_simulated']:g} days: "
            f"Δv {s['delta_v_m_s']['total_per_year']:.2f} m/s/yr, outside station "
            f"{100 * s['station_keeping']['time_outside_fraction']:.3f} %, attitude "
            f"{100 * s['attitude']['time_outside_fraction']:.3f} %>"
        )


def run(
    config: ConfigLike = None,
    *,
    scenario: Optional[str] = None,
    days: Optional[float] = None,
    scored_days: Optional[float] = None,
    controller=None,
    quantizer=None,
    out=None,
    progress: bool = True,
) -> Run:
    """One closed-loop run (``geokeep run``).

    ``config`` is a dict, TOML text or a path, on top of the scenario it names or ``scenario``
    (default ``paper``). ``days`` defaults to the paper's 425, ``scored_days`` to
    its 365 of 425 (that fraction of a shorter run). ``controller`` and ``quantizer`` are a
    registered kind (``"lqr"``, ``"sigma-delta"``) or a Python object (:class:`Controller`,
    :class:`Quantizer`) run inside the loop. With ``out``, the run's files and report are
    written there. The interpreter is released while Rust works; Ctrl-C stops the run with
    ``KeyboardInterrupt``.
    """
    overrides = {}
    if isinstance(controller, str):
        overrides["controller.kind"] = controller
        controller = None
    if isinstance(quantizer, str):
        overrides["quantizer.kind"] = quantizer
        quantizer = None
    checked = _checked(config, scenario, overrides)
    days = 425.0 if days is None else float(days)
    with _Progress(progress, "run") as bar:
        native = _geokeep.run(checked, days, scored_days, controller, quantizer, bar.callback())
    result = Run(native)
    if out is not None:
        result.write(out)
    return result


def grid(spec, out, jobs: Optional[int] = None, *, progress: bool = True):
    """Runs an experiment grid into ``out`` and returns ``grid.csv`` (``geokeep grid run``).

    ``spec`` is a path, TOML text or a dict of the spec (grids/*.toml). Finished cells are
    skipped, so a grid interrupted (Ctrl-C) or extended goes on where it stopped. ``jobs``
    defaults to the cores (or ``SLURM_CPUS_PER_TASK``). Returns a DataFrame (a dict of NumPy
    arrays without pandas).
    """
    if isinstance(spec, Mapping):
        text, origin, spec_dir = _geokeep.to_toml_text(dict(spec)), "<dict>", "."
    else:
        text, origin = _source(spec)
        spec_dir = str(pathlib.Path(origin).parent) if origin != "<string>" else "."
    with _Progress(progress, "grid") as bar:
        path = _geokeep.grid(text, origin, spec_dir, os.fspath(out), jobs, bar.callback())
    return _frame(pathlib.Path(path).read_bytes())


class Reproduction(dict):
    """What :func:`reproduce` did: ``report`` (its path), ``wall_time_s`` and, per case,
    ``summaries[case]`` (``summary.json`` as a dict)."""

    def __init__(self, report: str, wall_time_s: float, summaries: dict, wall_times: dict):
        super().__init__(summaries)
        self.report = pathlib.Path(report)
        self.wall_time_s = wall_time_s
        self.summaries = summaries
        self.wall_times = wall_times


def reproduce(
    out="out/reproduce",
    *,
    config: ConfigLike = None,
    scenario: Optional[str] = None,
    days: Optional[float] = None,
    scored_days: Optional[float] = None,
    cases: Optional[Sequence[str]] = None,
    jobs: Optional[int] = None,
    progress: bool = True,
) -> Reproduction:
    """Reproduces the paper into ``out`` (``geokeep reproduce``): its cases in parallel, each
    in ``out/<case>/``, and ``out/report.md``. A failed case raises :class:`GeokeepError`
    after the report is written."""
    checked = _checked(config, scenario)
    days = 425.0 if days is None else float(days)
    with _Progress(progress, "reproduce") as bar:
        report, wall, outcomes = _geokeep.reproduce(
            checked, os.fspath(out), days, scored_days,
            list(cases) if cases is not None else None, jobs, bar.callback())
    summaries = {name: json.loads(s) for name, s, _, _ in outcomes if s is not None}
    failed = {name: e for name, s, e, _ in outcomes if s is None}
    if failed:
        raise GeokeepError(
            "cases failed: " + "; ".join(f"{k}: {v}" for k, v in failed.items())
            + f" (see {report})"
        )
    return Reproduction(report, wall, summaries, {n: w for n, _, _, w in outcomes})


def model(config: ConfigLike = None, *, scenario: Optional[str] = None) -> dict:
    """The linear model (eq. 7), the MPC weights (eq. 10), the DARE solution ``P`` and the LQR
    gain ``K_lqr`` as NumPy arrays (the content of ``geokeep model export``)."""
    return _arrays(json.loads(_geokeep.model_export(_checked(config, scenario))))


def qp_samples(
    config: ConfigLike = None,
    count: int = 1,
    *,
    scenario: Optional[str] = None,
    controller: str = "qp-mpc",
) -> list:
    """The QPs the QP MPC solves in ``count`` control periods on the discrete linear model
    (``geokeep qp-sample``), each a dict of NumPy arrays; ``controller="milp-mpc"`` gives its
    MIQPs."""
    if controller not in ("qp-mpc", "milp-mpc"):
        raise ValueError(f'controller = {controller!r}: "qp-mpc" or "milp-mpc"')
    texts = _geokeep.qp_samples(_checked(config, scenario), int(count), controller == "milp-mpc")
    return [_arrays(json.loads(t)) for t in texts]


def ephemeris(epoch: str) -> dict:
    """The analytic Sun and Moon positions (geocentric, J2000, m) and the Earth's orientation
    of date at ``epoch`` (ISO 8601 UTC) that the truth uses (``geokeep ephemeris``)."""
    return _arrays(json.loads(_geokeep.ephemeris(str(epoch))))
