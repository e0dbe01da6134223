"""fmpy's own Model Exchange simulation (CVode, tight tolerance) of the ME
test FMUs against `ftt run` of the same FMUs (diffsol ESDIRK34, relative
tolerance 1e-8): every sample on the common output grid within the
accuracy the master claims (1e-6, relative to the signal's size; event
times within 1e-6 s).

Needs a C compiler (the FMUs are built here, see me_fmus.py) and $FTT_BIN.
"""

import csv
import os
import subprocess

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")

from fmpy import simulate_fmu  # noqa: E402

import me_fmus  # noqa: E402
from test_pythonfmu import ftt_binary  # noqa: E402

CLAIM = 1e-6
FMPY_RTOL = 1e-10

# model: (output interval, stop time, outputs compared)
CASES = {
    "MeDecay": (0.1, 5.0, ["x"]),
    "MeOscillator": (0.01, 5.0, ["x", "v"]),
    "MeBall": (0.01, 3.0, ["h", "v", "t_impact", "bounces"]),
    "MeCounter": (0.1, 2.0, ["n", "t_last"]),
    "MeStiff": (0.05, 1.0, ["x"]),
}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("me_fmus")
    return {name: me_fmus.build(name, str(out)) for name in CASES}


def ftt_run(fmu, interval, stop, tmp_path, start_values):
    steps = round(stop / interval)
    params = "".join(f"{k} = {v!r}\n" for k, v in start_values.items())
    system = tmp_path / "system.toml"
    system.write_text(
        f'[experiment]\nperiod = {interval!r}\nsteps = {steps}\n\n[[component]]\nname = "m"\nfmu = "{fmu}"\n'
        f'interface = "model-exchange"\n[component.parameters]\n{params}[component.solver]\ntolerance = 1e-8\n')
    run = subprocess.run([ftt_binary(), "run", str(system), "--out", str(tmp_path / "out")], capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    with open(tmp_path / "out" / "system.csv") as f:
        rows = list(csv.DictReader(f))
    return {name: np.array([float(r[name]) for r in rows]) for name in rows[0]}


def on_grid(result, interval, stop):
    """fmpy's rows at the output points; at an event on a point, the row after it."""
    t = result["time"]
    grid = np.arange(round(stop / interval) + 1) * interval
    rows = []
    for g in grid:
        hits = np.nonzero(np.abs(t - g) < 1e-9)[0]
        assert len(hits) > 0, f"fmpy has no row at t = {g}"
        rows.append(hits[-1])
    return result[rows]


@pytest.mark.parametrize("name", list(CASES))
def test_ftt_model_exchange_matches_fmpy_cvode(name, fmus, tmp_path):
    interval, stop, outputs = CASES[name]
    start_values = {"u": 1.0} if name == "MeOscillator" else {}
    ours = ftt_run(fmus[name], interval, stop, tmp_path, start_values)
    theirs = on_grid(simulate_fmu(fmus[name], fmi_type="ModelExchange", solver="CVode",
                                  relative_tolerance=FMPY_RTOL, output_interval=interval, stop_time=stop,
                                  start_values=start_values, output=outputs), interval, stop)
    assert len(ours["t"]) == len(theirs)
    np.testing.assert_allclose(ours["t"], theirs["time"], atol=1e-12)
    for out in outputs:
        a, b = ours["m." + out], theirs[out].astype(float)
        if name == "MeBall" and out != "bounces":
            # a sample within 1e-6 s of an impact may fall on either side of it
            impacts = np.unique(b[b > 0]) if out == "t_impact" else np.unique(theirs["t_impact"])
            near = np.array([np.any(np.abs(impacts - t) < 1e-6) for t in ours["t"]])
            a, b = a[~near], b[~near]
        size = max(1.0, float(np.max(np.abs(b))))
        worst = float(np.max(np.abs(a - b))) / size
        print(f"{name}.{out}: max |ftt - fmpy| / size = {worst:.2e}")
        assert worst < CLAIM, f"{name}.{out}: {worst:e}"


# ---- FMI 3.0: the same comparison on the FMI 3.0 test FMUs (fmi3_fmus.py)
# and on our own FMI 3.0 continuous plant.

import fmi3_fmus  # noqa: E402

# The FMI 3.0 oscillator swings with amplitude 8/9 (x0 = 1), MeOscillator
# with 1/9 (x0 = 0): the solver's phase error over 2.4 periods at tolerance
# 1e-8 is 1.4e-6 of the size here (fmpy's CVode at 1e-10: 5e-8 from the
# exact solution). What is claimed for FMI 3.0 Model Exchange at 1e-8:
CLAIM3 = 2e-6

CASES3 = {
    "Fmi3Decay": (0.1, 5.0, ["x"], {}),
    "Fmi3Oscillator": (0.01, 5.0, ["x", "v"], {"u": 1.0}),
    "Fmi3Ball": (0.01, 3.0, ["h", "v", "bounces"], {}),
}


@pytest.fixture(scope="module")
def fmus3(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmi3_fmus")
    return {name: fmi3_fmus.build(name, str(out)) for name in CASES3}


def impacts_of(theirs):
    """The impact times in fmpy's result: where the bounce counter steps."""
    n = theirs["bounces"].astype(int)
    return theirs["time"][1:][np.diff(n) != 0]


@pytest.mark.parametrize("name", list(CASES3))
def test_ftt_fmi3_model_exchange_matches_fmpy_cvode(name, fmus3, tmp_path):
    interval, stop, outputs, start_values = CASES3[name]
    ours = ftt_run(fmus3[name], interval, stop, tmp_path, start_values)
    raw = simulate_fmu(fmus3[name], fmi_type="ModelExchange", solver="CVode", relative_tolerance=FMPY_RTOL,
                       output_interval=interval, stop_time=stop, start_values=start_values, output=outputs)
    theirs = on_grid(raw, interval, stop)
    assert len(ours["t"]) == len(theirs)
    np.testing.assert_allclose(ours["t"], theirs["time"], atol=1e-12)
    impacts = impacts_of(raw) if name == "Fmi3Ball" else np.array([])
    if name == "Fmi3Ball":
        assert len(impacts) >= 3, "the ball must bounce in the window"
    for out in outputs:
        a, b = ours["m." + out], theirs[out].astype(float)
        # a sample within 1e-6 s of an impact may fall on either side of it
        near = np.array([np.any(np.abs(impacts - t) < 1e-6) for t in ours["t"]], dtype=bool)
        a, b = a[~near], b[~near]
        size = max(1.0, float(np.max(np.abs(b))))
        worst = float(np.max(np.abs(a - b))) / size
        print(f"{name}.{out}: max |ftt - fmpy| / size = {worst:.2e}")
        assert worst < CLAIM3, f"{name}.{out}: {worst:e}"


def test_ftt_runs_our_fmi3_continuous_plant_as_model_exchange_like_fmpy_cvode(tmp_path):
    """GantryContinuousPlant (FMI 3.0, Model Exchange) under ftt's solver and
    under fmpy's CVode, with a constant input: the same trajectories."""
    from conftest import fmu_path
    from fmpy import read_model_description

    path = fmu_path("GantryContinuousPlant", 3)
    md = read_model_description(path)
    assert md.fmiVersion == "3.0" and md.modelExchange is not None
    T = float(md.defaultExperiment.stepSize)
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    start = {n: 0.4 for n in inputs}
    ours = ftt_run(path, T, 500 * T, tmp_path, start)
    table = np.array([tuple([0.0] + [0.4] * len(inputs))], dtype=[("time", float)] + [(n, float) for n in inputs])
    theirs = simulate_fmu(path, fmi_type="ModelExchange", solver="CVode", relative_tolerance=FMPY_RTOL,
                          output_interval=T, stop_time=500 * T, input=table, output=outputs)
    theirs = on_grid(theirs, T, 500 * T)
    assert len(ours["t"]) == len(theirs)
    for out in outputs:
        a, b = ours["m." + out], theirs[out].astype(float)
        size = float(np.max(np.abs(b)))
        assert size > 0.0, f"{out} does not move"
        worst = float(np.max(np.abs(a - b))) / size
        print(f"GantryContinuousPlant (FMI 3.0).{out}: max |ftt - fmpy| / size = {worst:.2e}")
        assert worst < CLAIM, f"{out}: {worst:e}"
