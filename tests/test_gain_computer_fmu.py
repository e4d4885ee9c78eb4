"""Controller8080.fmu with gain_source = "computed": the second 8080 inside the FMU (fmpy, the built FMU),
its outputs, zero orders (no gains) until the first set, the window's set in use, state and replay bit for bit."""

from __future__ import annotations

import pytest

from controller_fmu import channels as ch
from controller_fmu.build.gain_computer_rom import reference_gains
from controller_fmu.design import fp24_riccati as fr
from controller_fmu.gain_table import THESIS_SCHEDULE
from fmu_common.thesis import SAMPLE_PERIOD as H
from fmu_common.units import FT
from orchestrator.fmu_instance import FmuCallError, FmuInstance

OUT = ("stern_plane_order", "bow_plane_order", "cycles", "gain_computer_busy", "gain_solutions",
       "gain_solution_cycles", *(f"gain_{p}_{i}" for p in ("stern", "bow") for i in range(1, 5)))
SPEED = 12.3 * 1.689 * FT        # between two table speeds


def _run(fmu, n, outputs=OUT, **inputs):
    for name, value in inputs.items():
        fmu.set(name, value)
    rows = []
    for _ in range(n):
        fmu.do_step(fmu.time, H)
        rows.append(tuple(fmu.get(name) for name in outputs))
    return rows


def _inputs():
    return dict(depth=160 * FT, ordered_depth=150 * FT, pitch=0.02, ordered_pitch=0.0, speed=SPEED, c1=8.8)


@pytest.fixture(scope="module")
def controller(fmu_dir):
    return fmu_dir / "Controller8080.fmu"


@pytest.mark.parametrize("estimator", [e.value for e in ch.RateEstimator])
def test_computed_gains_give_zero_orders_until_posted_then_the_solution(controller, estimator):
    with FmuInstance(controller) as table, FmuInstance(controller) as comp:
        table.initialize(parameters={"rate_estimator": estimator})
        comp.initialize(parameters={"gain_source": "computed", "rate_estimator": estimator})
        t_rows, c_rows = _run(table, 8, **_inputs()), _run(comp, 8, **_inputs())
    first = next(k for k, r in enumerate(c_rows) if r[4] == 1)
    assert first >= 1 and all(r[3] for r in c_rows[:first])               # busy, no set yet
    # no table in the computed ROM: zero orders meanwhile (10 ft off the order, the table's are not zero)
    assert all(r[:2] == (0.0, 0.0) for r in c_rows[:first]) and all(r[:2] != (0.0, 0.0) for r in t_rows[:first])
    assert c_rows[first][:2] != t_rows[first][:2]                         # c1 = 8.8: its own gains
    posted = c_rows[first]
    assert not posted[3] and posted[5] > 1_000_000                         # T-states of the solution
    assert posted[5] <= (first + 1) * H * 2_000_000
    want = reference_gains("thesis", round(SPEED / ch.SPEED.lsb), 9011, 10240, THESIS_SCHEDULE.w1[2],
                           THESIS_SCHEDULE.w2[2])
    err = fr.order_error_bound(list(posted[6:]), want)
    corner = fr.order_error_bound(want, [0.0] * 8)
    assert max(e / c for e, c in zip(err, corner)) < 3e-4
    assert all(r[6:] == (0.0,) * 8 and r[4] == 0 for r in t_rows)          # table mode: nothing computed


def test_state_mid_solution_restores_both_cpus_and_replays_bit_for_bit(controller):
    with FmuInstance(controller) as fmu:
        fmu.initialize(parameters={"gain_source": "computed"})
        _run(fmu, 1, **_inputs())                                           # solving now
        state = fmu.get_state()
        once = _run(fmu, 6, speed=8 * 1.689 * FT)
        fmu.set_state(state)
        again = _run(fmu, 6, speed=8 * 1.689 * FT)
        fmu.free_state(state)
    assert once == again and once[-1][4] >= 1


def test_a_wrong_gain_source_is_refused_by_name(controller):
    with FmuInstance(controller) as fmu:
        fmu.initialize(parameters={"gain_source": "solved"})
        with pytest.raises(FmuCallError):
            fmu.do_step(0.0, H)
        assert any("gain_source" in m and "solved" in m for m in fmu.errors())
