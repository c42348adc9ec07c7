"""pbxmat campaign end to end: a latent-threshold stand-in through the CLI and the executor
(local pool and a 2-worker Dask LocalCluster give identical shots), one tiny real-model
campaign, and bad input (one line, exit 2, nothing written); --scheduler on sweep and
critical-velocity."""

import json
import math
import sys
from dataclasses import dataclass

import cloudpickle
import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from cli import main
from criteria.campaign.designs import Bruceton, Grid
from criteria.campaign.run import ShotInput, run_campaign
from criteria.campaign.scatter import load_scatter, parse_scatter
from criteria.critical_velocity import Evaluation
from criteria.executor import open_executor
from pbxmat.parameters import load_parameters

# the stand-in below travels to Dask's spawned workers by value
cloudpickle.register_pickle_by_value(sys.modules[__name__])

PARAMS = load_parameters()
MU, SIGMA = math.log10(2.0), 0.05  # the stand-in's threshold: H50 = 2 m


@dataclass(frozen=True)
class LatentThreshold:
    """A sample's threshold level is MU + SIGMA z, z the standardised crack.mu_s of the sample
    (normal in the test's scatter file): go when the shot's level reaches it.  Same
    constructor as ShotEvaluator, no model."""

    params: object = None
    cells: int = 0
    duration_s: float = 0.0
    g: float = 9.80665
    model: str = "column"
    element_size_m: float | None = None

    def __call__(self, shot: ShotInput) -> Evaluation:
        z = (dict(shot.values)["crack.mu_s"] - 0.35) / 0.035
        go = shot.level >= MU + SIGMA * z
        return Evaluation(shot.velocity_m_s(self.g), go, 5e-5 if go else None,
                          "E" if go else None, "wall" if go else None)


SCATTER_TOML = """
[crack.mu_s]
distribution = "normal"
mean = 0.35
sd = 0.035
lo = 0.175
hi = 0.525
unit = "1"
source = "[C] test: +-5 sd"
"""


@pytest.fixture
def scatter_file(tmp_path):
    path = tmp_path / "scatter.toml"
    path.write_text(SCATTER_TOML)
    return path


@pytest.fixture
def stand_in(monkeypatch):
    monkeypatch.setattr("criteria.campaign.run.ShotEvaluator", LatentThreshold)


def invoke(args):
    return CliRunner().invoke(main, ["campaign", *args])


def test_bruceton_campaign_with_replicates_writes_every_output(tmp_path, scatter_file,
                                                               stand_in):
    out = tmp_path / "c"
    r = invoke(["--design", "bruceton", "--shots", "30", "--start", "2.6", "--step", "0.05",
                "--scatter", str(scatter_file), "--seed", "3", "--replicates", "4",
                "--shot-counts", "10,20,30", "--workers", "2", "--out", str(out)])
    assert r.exit_code == 0, r.output
    names = {p.name for p in out.iterdir()} - {".pbxmat-run"}  # the run marker (pbxmat.output)
    assert names == {"shots.csv", "estimate.json", "updown.png", "probability.png",
                     "replicates.csv", "precision.csv", "precision.png"}
    shots = pd.read_csv(out / "shots.csv")
    assert len(shots) == 120 and list(shots.columns[:5]) == [
        "replicate", "shot", "height_m", "velocity_m_s", "log10_height_m"]
    assert np.allclose(shots["velocity_m_s"], np.sqrt(2 * 9.80665 * shots["height_m"]))
    first = shots[shots["replicate"] == 0]
    assert first["height_m"].iloc[0] == pytest.approx(2.6)
    steps = np.diff(first["log10_height_m"])  # the up-and-down rule, shot by shot
    assert np.allclose(steps, np.where(first["go"].iloc[:-1], -0.05, 0.05))
    est = json.loads((out / "estimate.json").read_text())
    assert est["design"] == "bruceton" and est["seed"] == 3 and est["evaluations"] == 120
    assert est["g_m_s2"] == 9.80665 and est["design_options"]["step_log10_m"] == 0.05
    assert est["identified"] and est["H50_m"] == pytest.approx(2.0, rel=0.15)
    lo, hi = est["H50_ci_m"]["likelihood_ratio"]
    assert lo < est["H50_m"] < hi
    assert est["v50_m_s"] == pytest.approx(math.sqrt(2 * 9.80665 * est["H50_m"]))
    assert est["dixon_mood"]["event"] in ("go", "no-go")
    assert est["pooled"]["shots"] == 120
    assert est["pooled"]["sigma_log10_m"] == pytest.approx(SIGMA, rel=0.5)
    table = pd.read_csv(out / "precision.csv")
    assert list(table["shots"]) == [10, 20, 30] and (table["replicates"] == 4).all()
    widths = table["ci_width_fisher_median_log10_m"].to_numpy()
    assert widths[2] < widths[0]  # more shots, narrower intervals


def test_same_seed_same_campaign_and_output_bit_for_bit(tmp_path, scatter_file, stand_in):
    args = ["--design", "neyer", "--shots", "12", "--low", "1.0", "--high", "4.0", "--step",
            "0.05", "--scatter", str(scatter_file), "--seed", "9", "--workers", "1"]
    for name in ("a", "b"):
        assert invoke([*args, "--out", str(tmp_path / name)]).exit_code == 0
    for f in ("shots.csv", "estimate.json"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes()


def test_grid_campaign_from_velocities(tmp_path, scatter_file, stand_in):
    out = tmp_path / "g"
    v = [math.sqrt(2 * 9.80665 * h) for h in (1.6, 1.9, 2.1, 2.5)]
    r = invoke(["--design", "grid", "--velocities", ",".join(f"{x:.6f}" for x in v),
                "--shots", "40", "--scatter", str(scatter_file), "--out", str(out), "--json"])
    assert r.exit_code == 0, r.output
    shots = pd.read_csv(out / "shots.csv")
    assert shots.groupby("height_m").size().tolist() == [10, 10, 10, 10]
    est = json.loads((out / "estimate.json").read_text())
    assert est["design_options"]["shots_per_height"] == 10 and est["identified"]


def test_langlie_campaign_and_the_identification_message_exit_1(tmp_path, stand_in):
    """A scatter that hardly moves the threshold (sd 1e-6 of mu_s): no overlap, the one-line
    message, exit status 1, and the outputs written all the same."""
    narrow = tmp_path / "narrow.toml"
    narrow.write_text(SCATTER_TOML.replace("sd = 0.035", "sd = 1e-9").replace(
        "lo = 0.175", "lo = 0.3499").replace("hi = 0.525", "hi = 0.3501"))
    out = tmp_path / "l"
    r = invoke(["--design", "langlie", "--shots", "8", "--low", "1.0", "--high", "4.0",
                "--scatter", str(narrow), "--out", str(out)])
    assert r.exit_code == 1
    assert "sigma cannot be identified: no overlap between go and no-go" in r.output
    est = json.loads((out / "estimate.json").read_text())
    assert est["identified"] is False and "H50_m" not in est and est["message"] in r.output
    assert (out / "probability.png").exists()


def test_pool_and_dask_local_cluster_give_identical_shots():
    """The same grid and the same sequential replicates through the serial executor, a
    2-process pool and a 2-worker Dask LocalCluster."""
    scatter = parse_scatter({"crack": {"mu_s": {
        "distribution": "normal", "mean": 0.35, "sd": 0.035, "lo": 0.175, "hi": 0.525,
        "unit": "1", "source": "[C] test"}}}, PARAMS)
    grid = Grid(tuple(np.log10([1.6, 2.0, 2.5])), 2)
    bruceton = Bruceton(math.log10(2.4), 0.04)
    results = {}
    for kind, (scheduler, workers) in {"serial": (None, 1), "pool": (None, 2),
                                       "dask": ("local-dask", 2)}.items():
        with open_executor(scheduler, workers) as ex:
            results[kind] = [run_campaign(d, LatentThreshold(), scatter, shots=6, seed=5,
                                          replicates=3, executor=ex).shots
                             for d in (grid, bruceton)]
    assert results["pool"] == results["serial"] == results["dask"]


def test_tiny_real_model_campaign(tmp_path):
    """Two Bruceton shots of the drop-weight model (8 cells, 60 us): 11 m/s ignites (by the
    sleeve-wall hot spot with the shipped v4 set), so the second shot is one step lower; the
    recorded ignition is the model's."""
    out = tmp_path / "real"
    r = invoke(["--design", "bruceton", "--shots", "2", "--start", "11m/s", "--step", "0.1",
                "--cells", "8", "--duration", "60e-6", "--workers", "1", "--out", str(out)])
    assert r.exit_code == 1  # two shots cannot identify sigma; outputs written
    shots = pd.read_csv(out / "shots.csv")
    assert shots["velocity_m_s"].iloc[0] == pytest.approx(11.0)
    assert bool(shots["go"].iloc[0]) and shots["mechanism"].iloc[0] == "wall"
    assert 0 < shots["ignition_time_s"].iloc[0] < 60e-6
    assert shots["log10_height_m"].iloc[1] == pytest.approx(shots["log10_height_m"].iloc[0] - 0.1)
    sample = load_scatter(None, PARAMS).sample(2, 1)
    assert shots["friction.mu_wall"].to_numpy() == pytest.approx(sample[:, -1])


@pytest.mark.parametrize("args, field", [
    (["--design", "bruceton", "--shots", "10", "--start", "1.0"], "--step"),
    (["--design", "bruceton", "--shots", "10", "--start", "1.0", "--step", "0"], "--step"),
    (["--design", "neyer", "--shots", "10", "--low", "1", "--high", "2"], "--step"),
    (["--design", "grid", "--shots", "10", "--heights", "1,2,3"], "--shots"),
    (["--design", "grid", "--shots", "10"], "--heights"),
    (["--design", "bruceton", "--shots", "10", "--start", "1", "--step", "0.1",
      "--shot-counts", "5,50"], "--shot-counts"),
    (["--design", "bruceton", "--shots", "0", "--start", "1", "--step", "0.1"], "--shots"),
    (["--design", "bruceton", "--shots", "10", "--start", "1", "--step", "0.1",
      "--scheduler", "udp://x"], "--scheduler"),
    (["--design", "bruceton", "--shots", "10", "--start", "1", "--step", "0.1",
      "--scheduler", "tcp://127.0.0.1:9"], "--scheduler"),
    (["--design", "bruceton", "--shots", "10", "--start", "1", "--step", "0.1",
      "--workers", "0"], "--workers"),
    (["--design", "bruceton", "--shots", "10", "--start", "1", "--step", "0.1",
      "--scatter", "missing.toml"], "--scatter"),
    (["--design", "bruceton", "--shots", "10", "--start", "1", "--step", "0.1",
      "-p", "crack.mu_s=9"], "crack.mu_s"),
])
def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path, args, field, monkeypatch):
    monkeypatch.setattr("criteria.executor.DASK_CONNECT_TIMEOUT_S", 1.0)
    out = tmp_path / "bad"
    r = invoke([*args, "--out", str(out)])
    assert r.exit_code == 2, r.output
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and field in lines[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_bad_scatter_bounds_exclude_the_mean_exit_2(tmp_path):
    bad = tmp_path / "s.toml"
    bad.write_text(SCATTER_TOML.replace("lo = 0.175", "lo = 0.4"))
    out = tmp_path / "o"
    r = invoke(["--design", "bruceton", "--shots", "4", "--start", "1", "--step", "0.1",
                "--scatter", str(bad), "--out", str(out)])
    assert r.exit_code == 2 and "exclude the mean 0.35" in r.output and not out.exists()


def test_interrupted_campaign_leaves_no_directory(tmp_path, scatter_file, monkeypatch):
    class Interrupting(LatentThreshold):
        def __call__(self, shot):
            raise KeyboardInterrupt

    monkeypatch.setattr("criteria.campaign.run.ShotEvaluator", Interrupting)
    out = tmp_path / "int"
    r = invoke(["--design", "bruceton", "--shots", "4", "--start", "1", "--step", "0.1",
                "--scatter", str(scatter_file), "--workers", "1", "--out", str(out)])
    assert r.exit_code != 0 and not out.exists() and list(tmp_path.iterdir()) == [scatter_file]


@pytest.mark.parametrize("command", [["sweep", "--velocities", "4,5"], ["critical-velocity"]])
def test_sweep_and_critical_velocity_refuse_a_bad_scheduler(tmp_path, command):
    out = tmp_path / "x"
    r = CliRunner().invoke(main, [*command, "--scheduler", "local", "--out", str(out)])
    assert r.exit_code == 2 and "--scheduler" in r.output and not out.exists()


def test_sweep_through_a_process_pool_equals_the_serial_sweep():
    """The sweep's velocities through the executor: same table, traces and failures, in the
    input order."""
    from test_criteria_dropweight import SyntheticRuns

    from criteria.sweep import sweep

    vs = [11.0, 4.0, 4.5, 6.0]
    serial = sweep(vs, SyntheticRuns(), PARAMS, progress=False)
    with open_executor(None, 2) as ex:
        pooled = sweep(vs, SyntheticRuns(), PARAMS, progress=False, executor=ex)
    assert [e.velocity_m_s for e in pooled.evaluations] == vs
    pd.testing.assert_frame_equal(serial.table, pooled.table)
    pd.testing.assert_frame_equal(serial.traces, pooled.traces)
    assert serial.evaluations == pooled.evaluations
