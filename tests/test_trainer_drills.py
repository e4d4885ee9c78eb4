"""Casualty drills (docs/trainer.md, "Casualty drills"): each drill's casualty acts on the real FMUs (the
pythonfmu pair build.py makes) as it says, the trainee's orders do not undo it, the 8080 autopilot's own
recovery from the same casualty is computed beside it, and the result is kept; the instructor's named
casualties are checked and injected."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

from orchestrator.trainer import drills, exercises, instructor, protocol
from orchestrator.trainer.server import Trainer
from orchestrator.trainer.session import Session

DRILLS = [name for name, e in exercises.EXERCISES.items() if e.casualty is not None]


@pytest.fixture(scope="module")
def trainer(fmu_dir, tmp_path_factory):
    t = Trainer(fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu",
                results=tmp_path_factory.mktemp("drills") / "results.sqlite")
    yield t
    t.scores.close()


def _fly(trainer, name, orders):
    """The drill flown in manual mode with `orders` (Commands fields) given at the casualty; the samples."""
    session = Session(trainer.plant_fmu, trainer.controller_fmu, judge=trainer.judge, on_result=trainer._keep_result)
    session.trainee = "drill test"
    session.set_mode("manual")
    session.set_commands(stern_plane_deg=0.0, bow_plane_deg=0.0)
    attempt, scenario = trainer._prepare_exercise(name)
    session.start_exercise(attempt, scenario)
    session.pause()
    samples = []
    while not attempt.done:
        samples += session.single_step()
        if samples[-1]["t_s"] == attempt.exercise.event_s + 1.0:
            session.set_commands(**orders)
    return session, attempt, samples


def test_the_drills_are_offered_with_their_casualty(trainer):
    assert DRILLS == ["drill-jam-dive", "drill-jam-rise", "drill-bow-jam", "drill-loss-of-propulsion",
                      "drill-flooding"]
    offered = {e["name"]: e for e in trainer.hello(type("S", (), {"id": "0" * 32, "h": 0.5})())["exercises"]}
    assert {n: offered[n]["casualty"] for n in DRILLS} == {n: n[len("drill-"):] for n in DRILLS}
    assert {c["name"] for c in instructor.named_casualties(trainer.casualties)} == set(drills.CASUALTIES)


@pytest.mark.parametrize("name, surface, sign", [("drill-jam-dive", "stern_plane_deg", +1),
                                                 ("drill-jam-rise", "stern_plane_deg", -1),
                                                 ("drill-bow-jam", "bow_plane_deg", -1)])
def test_a_jam_drives_the_plane_to_full_then_holds_it_against_the_orders(trainer, name, surface, sign):
    # the trainee orders the jammed plane the other way as soon as the casualty starts
    session, attempt, samples = _fly(trainer, name, {surface: -sign * 36.0})
    try:
        event = attempt.exercise.event_s
        before = [s for s in samples if s["t_s"] <= event]
        assert all(s[surface] == 0.0 for s in before)
        # the CSV's casualties column says from which step on the jam input was set
        rows = list(csv.reader(io.StringIO(session.csv())))
        part = [r for r in rows[2:] if r[-4].endswith(f"exercise {name}")]
        jam_input = surface.replace("_deg", "_jammed")
        first = next(float(r[0]) for r in part if f"{jam_input}=True" in r[-1])
        after = [s for s in samples if s["t_s"] >= first]
        # at the limit less the dead zone when it stopped (36 - 0.5 deg), and it stays there
        assert after[0][surface] == pytest.approx(sign * 35.5)
        assert {s[surface] for s in after} == {after[0][surface]}
        assert first - event < 36.0 / 10.0 + 1.5       # driven at the 10 deg/s rate, then jammed
        depth = np.array([s["depth_ft"] for s in samples])
        dives = sign > 0 if surface == "stern_plane_deg" else sign < 0   # docs/plant.md's plane signs
        if dives:
            assert depth.max() > drills.DRILL_DEPTH_FT + 100   # the boat goes down
        else:
            assert depth.min() < drills.DRILL_DEPTH_FT - 100   # the boat goes up
        _compared(trainer, attempt, samples)
    finally:
        session.close()


def test_loss_of_propulsion_holds_the_speed_order_at_zero(trainer):
    session, attempt, samples = _fly(trainer, "drill-loss-of-propulsion", {"command_speed_ftps": 40.0})
    try:
        speed = [s["speed_ftps"] for s in samples if s["t_s"] > attempt.exercise.event_s + 1.0]
        assert speed == sorted(speed, reverse=True) and speed[-1] < speed[0] - 10.0   # falls, full ahead or not
        assert session.status()["named_casualties"][0]["holds"] == [{"input": "command_speed", "value": 0.0}]
        _compared(trainer, attempt, samples)
    finally:
        session.close()


def test_flooding_fills_the_compartment_at_its_rate_and_the_boat_goes(trainer):
    session, attempt, samples = _fly(trainer, "drill-flooding", {})
    try:
        flooded = session.recorded("plant.flooded_water")
        t = session.recorded_time()
        event = attempt.exercise.event_s
        assert flooded[t <= event].max() == 0.0
        assert flooded[-1] == pytest.approx(drills.DRILL_FLOODING_KG_S * (t[-1] - event), rel=1e-6)
        # the engine room is aft: stern heavy, bow up, and at 20 kn with the planes at 0 she climbs
        pitch = np.array([s["pitch_deg"] for s in samples])
        depth = np.array([s["depth_ft"] for s in samples])
        assert pitch.max() > 5.0 and depth.min() < drills.DRILL_DEPTH_FT - 100
        _compared(trainer, attempt, samples)
    finally:
        session.close()


def test_the_trainees_blow_empties_the_main_ballast_tanks(trainer):
    session = Session(trainer.plant_fmu, trainer.controller_fmu, judge=trainer.judge)
    try:
        assert "blow" in trainer.schema and trainer.hello(session)["blow"] is True
        session.single_step()
        session.apply("blow", protocol.parse('{"type": "blow", "on": true}', trainer.schema).fields,
                      trainer._prepare_exercise)
        for _ in range(20):
            session.single_step()
        water, weight = session.recorded("plant.main_ballast_water"), session.recorded("plant.excess_weight")
        assert water[-1] < water[0] - 100_000.0 and weight[-1] < weight[0]   # kg out, N lighter
        assert session.status()["blow"] is True
        session.apply("blow", {"on": False}, trainer._prepare_exercise)   # valves shut: no more goes out
        session.single_step()
        left = session.recorded("plant.main_ballast_water")[-1]
        session.single_step()
        assert session.recorded("plant.main_ballast_water")[-1] == left
    finally:
        session.close()


def _compared(trainer, attempt, samples):
    """Scored on the recovery, with the 8080's own recovery from the same casualty beside it, and kept."""
    mine = attempt.score
    assert mine is not None and mine["deepest_ft"] == pytest.approx(max(s["depth_ft"] for s in samples))
    assert mine["collapse"] == (attempt.failed is not None) == (mine["total"] is None)
    autopilot = attempt._autopilot.result(timeout=120)
    assert set(autopilot) == set(mine) and autopilot != mine
    row = next(r for r in trainer.results.rows("drill test") if r["exercise"] == attempt.exercise.name)
    assert (row["total_points"], row["overshoot_ft"], row["failed"]) == (mine["total"], mine["overshoot_ft"],
                                                                         attempt.failed)
    # the autopilot's total, or None when its run had not finished as the attempt ended
    assert row["autopilot_total_points"] in (None, autopilot["total"])


def test_the_instructors_named_casualties_are_checked(trainer):
    sessions = {"s1": None}
    inputs = trainer.casualties

    def parse(message):
        return instructor.parse(json.dumps(message), sessions, inputs)

    got = parse({"type": "casualty", "session": "s1", "name": "flooding", "rate_kg_s": 500, "at_s": 20})
    assert got.fields["casualty"].holds == (("flooding_rate", 500.0),) and got.fields["at_s"] == 20.0
    assert parse({"type": "casualty", "session": "s1", "name": "jam-dive"}).fields["casualty"] is \
        drills.CASUALTIES["jam-dive"]
    for bad, field, words in (
            ({"name": "jam-sideways"}, "name", "not a casualty of this plant"),
            ({"name": "jam-dive", "rate_kg_s": 5}, "rate_kg_s", "only the flooding casualty"),
            ({"name": "flooding", "rate_kg_s": -1}, "rate_kg_s", "outside"),
            ({"name": "flooding", "rate_kg_s": 10 ** 400}, "rate_kg_s", "401-digit"),
            ({"name": "blow", "at_s": True}, "at_s", "not a simulated time")):
        with pytest.raises(protocol.Refused) as refused:
            parse({"type": "casualty", "session": "s1", **bad})
        assert refused.value.field == field and words in refused.value.message, refused.value.message


def test_a_named_casualty_injected_at_a_time_starts_there_and_clears(trainer):
    session = Session(trainer.plant_fmu, trainer.controller_fmu, judge=trainer.judge)
    try:
        session.inject_casualty(drills.flooding(5000.0), 5.0)
        assert session.status()["pending_named_casualties"] == [{"name": "flooding", "title": "flooding", "at_s": 5.0}]
        for _ in range(20):
            session.single_step()
        flooded, t = session.recorded("plant.flooded_water"), session.recorded_time()
        assert flooded[t <= 5.0].max() == 0.0 and flooded[-1] == pytest.approx(5000.0 * (t[-1] - 5.0))
        session.clear_casualties()
        for _ in range(4):
            session.single_step()
        assert session.recorded("plant.flooded_water")[-1] == flooded[-1]   # no more water comes in
        assert session.status()["named_casualties"] == []
    finally:
        session.close()
