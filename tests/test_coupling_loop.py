"""The master's coupling loop in C (orchestrator/coupling.py) against the Python loop (Stepper.step): the same
bits in every recorded signal, the same FmuCallError, stops at communication points, reuse after a reset,
and the Python loop wherever the library cannot be built."""

from __future__ import annotations

import ctypes
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from fmu_common.errors import InputError, ProjectError
from orchestrator import coupling
from orchestrator.connections import load_map
from orchestrator.fmu_instance import FmuCallError, FmuInstance
from orchestrator.master import Stopped, run, run_instances
from orchestrator.scenario import load_scenario
from tests.test_master_reuse import FAN_OUT   # one output feeding two inputs: element copies


@pytest.fixture(scope="module")
def fmi3_pair(tmp_path_factory) -> tuple[Path, Path]:
    """(plant, controller) of FMI 3.0, built as test_fmi3.py builds them."""
    from controller_fmu.build.native import build_native_fmi3 as controller
    from fmu_common.build.native import NativeSkipped
    from plant_fmu.build.native_fmu import build_native_fmi3 as plant
    out = tmp_path_factory.mktemp("fmus3")
    try:
        controller(out)
        plant(out)
    except NativeSkipped as exc:
        pytest.skip(f"FMI 3.0 units not buildable here: {exc}")
    return out / "fmi3" / "SubmarinePlant.fmu", out / "fmi3" / "Controller8080.fmu"


@pytest.fixture
def pair(request):
    """(plant, controller) of the pair named by the test's parameter."""
    if request.param == "native":
        return request.getfixturevalue("native_plant_fmu"), request.getfixturevalue("native_fmu")
    if request.param == "fmi3":
        return request.getfixturevalue("fmi3_pair")
    fmus = request.getfixturevalue("fmu_dir")
    return fmus / "SubmarinePlant.fmu", fmus / "Controller8080.fmu"


@pytest.fixture(autouse=True)
def c_loop_available():
    why = coupling.unavailable()
    if why and "no C compiler found" in why:
        pytest.skip(why)
    if why:
        pytest.fail(why)   # a compiler, and yet no library: a bug


def _short(name: str, duration: float):
    return replace(load_scenario(name), duration=duration)


def _assert_same_bits(a, b) -> None:
    assert a.signals.keys() == b.signals.keys()
    for name, values in a.signals.items():
        assert np.array_equal(values, b[name]), name
    assert np.array_equal(a.time, b.time)


# the depth order at 100 s, delivered mid-run: two segments at least
DEPTH = ("thesis-depth-60ft", 130.0)


@pytest.mark.parametrize("pair", ["native", "fmi3", "pythonfmu"], indirect=True)
@pytest.mark.parametrize("ordering", ["gauss-seidel", "jacobi"])
def test_the_c_loop_records_the_bits_of_the_python_loop(pair, ordering):
    scenario = _short(*DEPTH)
    c = run(scenario, *pair, ordering=ordering, loop="c")
    python = run(scenario, *pair, ordering=ordering, loop="python")
    assert (c.loop, python.loop) == ("c", "python")
    _assert_same_bits(c, python)
    assert np.ptp(c["plant.depth"]) > 0.3   # the order delivered at 100 s was obeyed: a manoeuvre compared
    # the figures keep their meaning: time inside each doStep and in the transfers, within the loop's time
    assert c.fmu_time.keys() == python.fmu_time.keys() == {"plant", "controller"}
    assert all(t > 0 for t in c.fmu_time.values()) and c.io_time > 0
    assert sum(c.fmu_time.values()) + c.io_time < c.loop_time


def test_copies_and_several_deliveries_give_the_same_bits(native_plant_fmu, native_fmu, tmp_path):
    """One output feeding two inputs (copied element by element), and a scenario with several command
    changes (the depth order at 100 s, an Integer and a Real weight at 150 s: each delivered between two
    segments)."""
    (tmp_path / "map.toml").write_text(FAN_OUT)
    cmap = load_map(tmp_path / "map.toml")
    scenario = _short("weight-change-15kn", 170.0)
    assert len({change.time for change in scenario.changes}) >= 2
    c = run(scenario, native_plant_fmu, native_fmu, cmap, loop="c")
    python = run(scenario, native_plant_fmu, native_fmu, cmap, loop="python")
    _assert_same_bits(c, python)
    assert np.array_equal(c["plant.bow_plane"], c["plant.stern_plane"]) and np.ptp(c["plant.stern_plane"]) > 0


def test_segments_of_one_step_give_the_same_bits(native_plant_fmu, native_fmu, monkeypatch):
    """No wall time for a segment: the C loop returns after every step; still the Python loop's bits."""
    monkeypatch.setattr(coupling, "SEGMENT_BUDGET", 0.0)
    scenario = _short("thesis-depth-60ft", 110.0)
    reached = []
    c = run(scenario, native_plant_fmu, native_fmu, loop="c", progress=reached.append)
    assert reached == [n * scenario.sample_period for n in range(1, 221)]
    _assert_same_bits(c, run(scenario, native_plant_fmu, native_fmu, loop="python"))


# A gain of the gain computer's (a raw word, 553376 from t = 1 s) wired to the plant's trim pump order
# (at most 1): the plant refuses it inside the loop, at the set (native: status error) or at the doStep
# (pythonfmu: discard), mid-segment.
GAIN_TO_PUMP = """[connections]
"controller.depth" = "plant.measured_depth"
"controller.pitch" = "plant.measured_pitch"
"controller.speed" = "plant.speed"
"plant.stern_plane_order" = "controller.stern_plane_order"
"plant.bow_plane_order" = "controller.bow_plane_order"
"plant.trim_pump_order" = "controller.gain_stern_1"
"""


@pytest.mark.parametrize("pair", ["native", "fmi3", "pythonfmu"], indirect=True)
@pytest.mark.parametrize("ordering", ["gauss-seidel", "jacobi"])
def test_a_call_failing_in_the_loop_raises_the_python_loops_error(pair, ordering, tmp_path):
    (tmp_path / "map.toml").write_text(GAIN_TO_PUMP)
    cmap = load_map(tmp_path / "map.toml")
    scenario = _short("speed-change-depth-60ft-computed", 10.0)
    said, times = {}, {}
    for loop in ("c", "python"):
        with FmuInstance(pair[0], "plant") as p, FmuInstance(pair[1], "controller") as c:
            with pytest.raises(FmuCallError) as info:
                run_instances(scenario, p, c, cmap, ordering, loop=loop)
            said[loop], times[loop] = str(info.value), (p.time, c.time)
    assert said["c"] == said["python"]
    at = {"gauss-seidel": 1, "jacobi": 1.5}[ordering]   # s: Jacobi passes the gain on a sample later
    assert said["c"].startswith("plant: ") and "trim_pump_order" in said["c"] and f" at t = {at} s failed" in said["c"]
    assert times["c"] == times["python"]   # each instance's time as do_step leaves it


def test_a_stop_comes_between_segments_at_a_communication_point(native_plant_fmu, native_fmu, monkeypatch):
    monkeypatch.setattr(coupling, "SEGMENT_BUDGET", 0.0)   # a segment per step: the stop lands on step 7
    scenario = _short(*DEPTH)
    asked = []

    def should_stop() -> bool:
        asked.append(True)
        return len(asked) > 7

    reached = []
    with pytest.raises(Stopped) as info:
        run(scenario, native_plant_fmu, native_fmu, should_stop=should_stop, progress=reached.append, loop="c")
    assert info.value.time == 7 * scenario.sample_period == reached[-1]


def test_a_stop_at_the_default_budget_reports_the_point_reached(native_plant_fmu, native_fmu):
    scenario = _short(*DEPTH)
    reached = []
    with pytest.raises(Stopped) as info:
        run(scenario, native_plant_fmu, native_fmu, should_stop=lambda: bool(reached), progress=reached.append,
            loop="c")
    h = scenario.sample_period
    assert info.value.time == reached[0] and info.value.time == round(info.value.time / h) * h
    assert 0 < info.value.time <= 100.0   # at the latest where the order is delivered (step 200)


@pytest.mark.parametrize("pair", ["native", "pythonfmu"], indirect=True)
def test_a_reset_pair_steps_in_c_as_a_fresh_pair_in_python(pair):
    first, scenario = _short("thesis-turn", 40.0), _short(*DEPTH)
    fresh = run(scenario, *pair, loop="python")
    with FmuInstance(pair[0], "plant") as p, FmuInstance(pair[1], "controller") as c:
        run_instances(first, p, c, loop="c")
        p.reset()
        c.reset()
        reused = run_instances(scenario, p, c, loop="c")
    assert reused.loop == "c"
    _assert_same_bits(reused, fresh)


def test_the_switch_chooses_the_python_loop(native_plant_fmu, native_fmu, monkeypatch):
    scenario = _short("thesis-depth-60ft", 20.0)
    assert run(scenario, native_plant_fmu, native_fmu).loop == "c"
    monkeypatch.setenv(coupling.LOOP_VARIABLE, "python")
    assert run(scenario, native_plant_fmu, native_fmu).loop == "python"
    assert run(scenario, native_plant_fmu, native_fmu, loop="c").loop == "c"   # the argument wins
    monkeypatch.setenv(coupling.LOOP_VARIABLE, "fortran")
    with pytest.raises(InputError, match="ORCHESTRATOR_LOOP='fortran': use c or python"):
        run(scenario, native_plant_fmu, native_fmu)
    with pytest.raises(InputError, match="loop 'fast': use one of auto, c, python"):
        run(scenario, native_plant_fmu, native_fmu, loop="fast")


def test_a_stand_in_in_python_takes_the_python_loop(native_plant_fmu, native_fmu):
    """An instance with an FmuInstance's interface in Python (plane_chatter's float64 controller, whose
    Transfers call Python functions) has no C functions: the Python loop runs it; loop="c" names why not."""
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from plane_chatter import Float64Controller
    scenario = _short("thesis-depth-60ft", 20.0)
    with FmuInstance(native_plant_fmu, "plant") as plant:
        assert run_instances(scenario, plant, Float64Controller(native_fmu, "lsq5")).loop == "python"
        plant.reset()
        with pytest.raises(ProjectError, match="controller: Float64Controller is not an FMU whose C functions"):
            run_instances(scenario, plant, Float64Controller(native_fmu, "lsq5"), loop="c")


def _changed_source(tmp_path: Path) -> Path:
    """coupling.c with one more comment line: another source, so another library to build."""
    source = tmp_path / "coupling.c"
    source.write_text(coupling.SOURCE.read_text() + f"/* {tmp_path.name} */\n")
    return source


def test_without_a_compiler_the_python_loop_runs(native_plant_fmu, native_fmu, tmp_path, monkeypatch):
    monkeypatch.setattr(coupling, "SOURCE", _changed_source(tmp_path))   # not built yet
    monkeypatch.setattr(coupling, "_ROOT", tmp_path)
    monkeypatch.setattr(coupling, "_LOADED", {})
    monkeypatch.setenv("CC", "no-such-cc")
    scenario = _short(*DEPTH)
    fallback = run(scenario, native_plant_fmu, native_fmu)
    assert fallback.loop == "python"
    assert "no C compiler found (CC=no-such-cc is not installed)" in coupling.unavailable()
    with pytest.raises(ProjectError, match="the C coupling loop is unavailable: no C compiler found"):
        run(scenario, native_plant_fmu, native_fmu, loop="c")
    assert not any(tmp_path.rglob("*.so"))
    monkeypatch.undo()   # the real library again
    _assert_same_bits(fallback, run(scenario, native_plant_fmu, native_fmu, loop="c"))


def test_a_changed_source_builds_a_library_of_its_own(tmp_path, monkeypatch):
    built = coupling.library_path()
    monkeypatch.setattr(coupling, "SOURCE", _changed_source(tmp_path))
    monkeypatch.setattr(coupling, "_ROOT", tmp_path)
    path = coupling.build()
    assert path.parent == tmp_path / "build" / "coupling" and path.is_file() and path.name != built.name
    assert [p.name for p in path.parent.iterdir()] == [path.name]   # written under a temporary name, renamed
    assert coupling.build() == path and path.stat().st_mtime_ns == coupling.build().stat().st_mtime_ns


_REALS = (ctypes.c_double, ctypes.c_float)
_INTEGERS = (ctypes.c_int8, ctypes.c_uint8, ctypes.c_int16, ctypes.c_uint16, ctypes.c_int32, ctypes.c_uint32,
             ctypes.c_int64, ctypes.c_uint64, ctypes.c_int, ctypes.c_long, ctypes.c_bool)   # FMI 2.0 and 3.0 types


def test_the_element_copies_convert_as_ctypes_assignment_does():
    """Every copy the C loop makes (Real to Real, Integer or Boolean to Integer or Boolean, FMI 2.0 and 3.0
    types) against ctypes' `to[j] = frm[i]`, byte for byte, on values that round, overflow, wrap and truncate."""
    copy = ctypes.CDLL(str(coupling.build())).coupling_copy
    copy.argtypes, copy.restype = [ctypes.POINTER(coupling._Copy), ctypes.c_int32], None
    reals = (0.1, -0.0, 1 / 3, 1e300, -1e300, 3.4028235677973366e38, 1e-46, math.inf, -math.inf, math.nan)
    integers = (0, 1, -1, 2, 127, 128, 255, 256, -129, 65535, -32769, 2**31, -2**31 - 1, 2**32 + 5, 2**63 - 1,
                -2**63, 2**64 - 1)
    cases = [(a, b, reals) for a in _REALS for b in _REALS] + [(a, b, integers) for a in _INTEGERS for b in _INTEGERS]
    for to_type, from_type, values in cases:
        n = len(values)
        frm = (from_type * (n + 1))(*[from_type(v).value for v in values])   # stored as ctypes stores them
        if from_type is ctypes.c_bool:
            ctypes.memset(ctypes.addressof(frm) + n, 2, 1)   # a true other than 1
        by_python, by_c = (to_type * (n + 1))(), (to_type * (n + 1))()
        for i in range(n + 1):
            by_python[i] = frm[i]
        rows = [coupling.copy_row(by_c, i, frm, i) for i in range(n + 1)]
        copy((coupling._Copy * len(rows))(*(coupling._Copy(*row) for row in rows)), len(rows))
        assert bytes(by_c) == bytes(by_python), (to_type.__name__, from_type.__name__)
    assert coupling.copy_row((ctypes.c_int32 * 1)(), 0, (ctypes.c_double * 1)(), 0) is None   # Real to Integer
