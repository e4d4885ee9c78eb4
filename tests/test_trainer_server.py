"""The trainer's server: a real uvicorn on a free localhost port in a thread, real FMUs (the
pythonfmu pair build.py makes), a real WebSocket client (websockets). Pacing is checked on a Session with an
injected clock (deterministic) and once, loosely, against the real clock through the server."""

from __future__ import annotations

import asyncio
import csv
import io
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import httpx
import pytest
import uvicorn
import websockets

from fmu_common.errors import InputError
from fmu_common.units import FT, KNOT
from orchestrator.master import run
from orchestrator.report import csv_text
from orchestrator.scenario import trim_scenario
from orchestrator.trainer import exercises
from orchestrator.trainer.server import CLOSE_FULL, CLOSE_IDLE, CLOSE_LIFETIME, Trainer, listen, uvicorn_config
from orchestrator.trainer.session import MAX_LAG_S, Session, free_play

ROOT = Path(__file__).resolve().parent.parent
H = 0.5   # s, the controller's sample period
DRILLS = ["drill-jam-dive", "drill-jam-rise", "drill-bow-jam", "drill-loss-of-propulsion", "drill-flooding"]
# the plant's inputs the controller does not feed (it feeds the rudder since its heading autopilot)
OFFERED = ["command_speed", "stern_plane_jammed", "bow_plane_jammed", "rudder_jammed", "flooding_rate",
           "main_ballast_blow"]


@pytest.fixture(scope="module")
def pair(fmu_dir):
    return fmu_dir / "SubmarinePlant.fmu", fmu_dir / "Controller8080.fmu"


class Served:
    """make_app(Trainer(...)) under uvicorn in a thread, on a port the OS chose."""

    def __init__(self, trainer: Trainer):
        self.trainer = trainer
        self.sock = listen("127.0.0.1", 0)
        self.port = self.sock.getsockname()[1]
        self.server = uvicorn.Server(uvicorn_config(trainer))
        self.thread = threading.Thread(target=self.server.run, kwargs={"sockets": [self.sock]}, daemon=True)
        self.thread.start()
        deadline = time.monotonic() + 20
        while not self.server.started:
            assert time.monotonic() < deadline, "uvicorn did not start"
            time.sleep(0.01)

    @property
    def ws(self) -> str:
        return f"ws://127.0.0.1:{self.port}/ws"

    @property
    def http(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def stop(self) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=30)
        self.sock.close()
        assert not self.thread.is_alive()


@pytest.fixture
def served(pair):
    s = Served(Trainer(*pair, max_sessions=2))
    yield s
    s.stop()
    assert not s.trainer.sessions   # shutting down freed every session


def talk(coroutine):
    return asyncio.run(asyncio.wait_for(coroutine, timeout=60))


async def recv(ws, kind: str = "frame") -> dict:
    """The next message of `kind` (frames from the pump may come between)."""
    while True:
        message = json.loads(await ws.recv())
        if message["type"] == kind:
            return message


async def reply(ws, message: dict | str) -> dict:
    """Send, and return the server's answer to it: an error, or the frame that answers it."""
    await ws.send(message if isinstance(message, str) else json.dumps(message))
    while True:
        answer = json.loads(await ws.recv())
        if answer["type"] == "error" or (answer["type"] == "frame" and answer["reply_to"] is not None):
            return answer


# ---------------------------------------------------------------- pacing on an injected clock
class FakeClock:
    def __init__(self):
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def test_pacing_follows_the_factor_without_growing_lag(pair):
    clock = FakeClock()
    session = Session(*pair, clock=clock)
    try:
        session.set_factor(20.0)
        session.play()
        wall = 0.0
        lags = []
        for _ in range(320):              # 10 s of wall clock in frames of 1/32 s (exact in binary)
            clock.now += 0.03125
            wall += 0.03125
            session.advance(max_steps=1000)
            assert session.stepper.n == math.floor(wall * 20.0 / H)
            lags.append(session.lag_s)
        assert max(lags) == 0.0 and session.slipped_s == 0.0
        assert session.stepper.time == pytest.approx(200.0)   # 10 s wall at 20x
        session.set_factor(1.0)           # a new factor starts a new anchor: no jump
        n = session.stepper.n
        clock.now += 1.0
        session.advance(1000)
        assert session.stepper.n == n + 2
    finally:
        session.close()


def test_falling_behind_shows_as_lag_then_the_pace_slips(pair):
    clock = FakeClock()
    session = Session(*pair, clock=clock)
    try:
        session.set_factor(50.0)
        session.play()
        clock.now += 1.0                  # 100 samples due, 10 allowed per call
        session.advance(max_steps=10)
        assert session.stepper.n == 10
        assert session.lag_s == pytest.approx(90 * H / 50.0)     # 0.9 s of wall clock behind
        assert session.slipped_s == 0.0
        clock.now += 3.0                  # now more than MAX_LAG_S behind: re-anchored, not raced
        session.advance(max_steps=10)
        assert session.lag_s > MAX_LAG_S and session.slipped_s == session.lag_s
        n = session.stepper.n
        clock.now += 0.1
        session.advance(max_steps=1000)
        assert session.stepper.n == n + 10   # from the new anchor: 0.1 s at 50x
    finally:
        session.close()


def test_manual_plane_orders_move_the_plants_planes_at_the_rate_limit(pair):
    session = Session(*pair)
    try:
        session.set_mode("manual")
        session.set_commands(stern_plane_deg=20.0, bow_plane_deg=-6.0)
        seen = [session.single_step()[0] for _ in range(6)]
        # 10 deg/s from 0, stopping a dead zone (0.5 deg) short of the order (plant_fmu/actuators.py)
        assert [round(s["stern_plane_deg"], 9) for s in seen] == [5.0, 10.0, 15.0, 19.5, 19.5, 19.5]
        assert [round(s["bow_plane_deg"], 9) for s in seen] == [-5.0, -5.5, -5.5, -5.5, -5.5, -5.5]
        assert seen[-1]["stern_order_deg"] == 20.0
        assert seen[-1]["cycles"] > 0          # the controller still steps in manual mode
        assert seen[-1]["controller_stern_order_deg"] != 20.0
        session.set_mode("autopilot")            # its orders are passed on again
        after = session.single_step()[0]
        assert after["stern_order_deg"] == after["controller_stern_order_deg"]
    finally:
        session.close()


def test_throwing_the_limiter_switch_mid_run_is_as_if_it_had_always_been_there(pair):
    """In manual mode the plant's path does not depend on the controller, so a session whose limiter goes
    off at 5 s must show, from then on, the very passes of a session that had it off from the start."""
    switched, always_off = Session(*pair), Session(*pair)
    try:
        always_off.set_error_limiter(False)
        for session in (switched, always_off):
            session.set_mode("manual")
            session.set_commands(ordered_depth_ft=160.0, stern_plane_deg=-5.0)   # the limiter cuts 60 ft
        before = [(switched.single_step()[0], always_off.single_step()[0]) for _ in range(10)]
        assert all(a["clamp_flags"] != b["clamp_flags"] for a, b in before)   # it made a difference
        switched.set_error_limiter(False)
        assert switched.stepper.time == 5.0                                  # no restart
        keys = ("depth_ft", "controller_stern_order_deg", "controller_bow_order_deg", "clamp_flags",
                "dac_stern", "dac_bow", "cycles")
        after = [(switched.single_step()[0], always_off.single_step()[0]) for _ in range(20)]
        assert all({k: a[k] for k in keys} == {k: b[k] for k in keys} for a, b in after)
        assert switched.status()["error_limiter"] is False
    finally:
        switched.close()
        always_off.close()


def test_a_session_in_autopilot_scores_what_the_headless_run_scores(pair):
    """The session steps orchestrator.master's loop: its record of an exercise equals run()'s."""
    exercise = exercises.EXERCISES["depth-60ft"]
    scores = exercises.AutopilotScores()
    session = Session(*pair)
    try:
        from orchestrator.trainer.session import free_play
        scenario = exercise.scenario(free_play(), sea_available=True)
        autopilot = scores.get(exercise, scenario, *pair)
        session.start_exercise(exercises.Attempt(exercise, autopilot), scenario)
        while not session.exercise.done:
            session.single_step()
        autopilot.result(timeout=60)
        status = session.exercise.status()
        assert status["score"] == status["autopilot_score"]
        assert status["score"]["settle_time_s"] is not None and status["score"]["overshoot_ft"] < 1.0
        # the same exercise with the planes held at zero never gets there
        session.set_mode("manual")
        session.set_commands(stern_plane_deg=0.0, bow_plane_deg=0.0)
        session.start_exercise(exercises.Attempt(exercise, autopilot), scenario)
        while not session.exercise.done:
            session.single_step()
        manual = session.exercise.status()["score"]
        assert manual["settle_time_s"] is None and manual["total"] > status["score"]["total"]
    finally:
        session.close()
        scores.close()


def test_scores_follow_their_definitions():
    exercise = exercises.EXERCISES["depth-60ft"]       # 100 -> 160 ft at 10 s, within 1 ft
    t = [0.0, 10.0, 10.5, 11.0, 11.5, 12.0]
    depth = [100.0, 100.0, 150.0, 162.0, 160.5, 160.2]
    stern = [0.0, 0.0, 0.5, 1.0, 1.0, 1.0]            # deg: one 1 deg/s step each sample for two samples
    import numpy as np
    got = exercises.score(exercise, np.array(t), np.array(depth) * FT, np.radians(stern), np.zeros(6))
    assert got["settle_time_s"] == pytest.approx(1.5)       # inside the band from 11.5 s on
    assert got["overshoot_ft"] == pytest.approx(2.0)
    # rates (deg/s) over the 4 intervals from the event at 10 s: stern 1, 1, 0, 0; bow 0, 0, 0, 0
    assert got["plane_activity_deg_s"] == pytest.approx(math.sqrt(2 / 8))
    assert got["total"] == pytest.approx(1.5 / 10 + 2.0 + 0.5)


def test_sessions_made_in_threads_at_once_leave_the_process_in_its_folder(pair):
    """fmpy changes the process's folder while it loads a binary; without one-at-a-time loading, threads
    loading at once leave it in a temporary folder (seen: a relative FMU path then fails)."""
    from concurrent.futures import ThreadPoolExecutor
    folder = os.getcwd()
    with ThreadPoolExecutor(max_workers=4) as pool:
        for _ in range(3):
            sessions = list(pool.map(lambda _: Session(*pair), range(4)))
            assert os.getcwd() == folder
            for session in sessions:
                session.close()


# ---------------------------------------------------------------- through the server
def test_hello_then_frames_and_simulated_time_advances(served):
    async def go():
        async with websockets.connect(served.ws) as ws:
            hello = await recv(ws, "hello")
            assert len(hello["session"]) == 32 and hello["sample_period_s"] == H
            assert hello["limits"]["speed_factor_max"] == 50.0
            assert [e["name"] for e in hello["exercises"]] == ["depth-60ft", "periscope-depth", "turn", *DRILLS]
            first = await recv(ws)
            assert first["status"]["t_s"] == 0.0 and not first["status"]["running"]
            await ws.send(json.dumps({"type": "speed", "factor": 20}))
            await ws.send(json.dumps({"type": "control", "action": "play"}))
            start = time.monotonic()
            times = []
            while time.monotonic() - start < 1.5:
                frame = await recv(ws)
                times += [s["t_s"] for s in frame["samples"]]
            assert times == [H * (i + 1) for i in range(len(times))]   # every sample, in order
            wall = time.monotonic() - start
            # loose: the machine is shared; 20x for 1.5 s is 30 s simulated
            assert 0.5 * 20 * wall <= times[-1] <= 20 * wall + 2 * H
            assert frame["samples"][-1]["depth_ft"] == pytest.approx(100.0, abs=0.01)
    talk(go())


def test_pause_step_reset(served):
    async def go():
        async with websockets.connect(served.ws) as ws:
            await recv(ws, "hello")
            await recv(ws)
            await ws.send(json.dumps({"type": "speed", "factor": 50}))
            await ws.send(json.dumps({"type": "control", "action": "play"}))
            while (await recv(ws))["status"]["t_s"] < 5.0:
                pass
            await ws.send(json.dumps({"type": "control", "action": "pause"}))
            while (await recv(ws))["status"]["running"]:
                pass
            paused_at = (await reply(ws, {"type": "control", "action": "step"}))
            stepped = paused_at["samples"]
            assert len(stepped) == 1 and not paused_at["status"]["running"]
            t = stepped[0]["t_s"]
            await asyncio.sleep(0.3)     # paused: no frames, time stands
            again = await reply(ws, {"type": "control", "action": "step"})
            assert again["samples"][0]["t_s"] == t + H
            reset = await reply(ws, {"type": "control", "action": "reset"})
            assert reset["status"]["t_s"] == 0.0 and not reset["status"]["running"]
    talk(go())


def test_manual_orders_reach_the_plant_over_the_socket(served):
    async def go():
        async with websockets.connect(served.ws) as ws:
            await recv(ws, "hello")
            await recv(ws)
            await reply(ws, {"type": "mode", "mode": "manual"})
            await reply(ws, {"type": "manual", "stern_plane_deg": -12.0, "rudder_deg": 5.0})
            samples = [(await reply(ws, {"type": "control", "action": "step"}))["samples"][0] for _ in range(3)]
            assert [round(s["stern_plane_deg"], 9) for s in samples] == [-5.0, -10.0, -11.5]
            assert [round(s["rudder_deg"], 9) for s in samples] == [2.5, 4.5, 4.5]     # 5 deg/s rudder
            assert samples[-1]["stern_order_deg"] == -12.0
    talk(go())


BAD = [
    ("not json at all", None, "not JSON"),
    ("[1, 2]", None, "JSON object"),
    (json.dumps({"type": "fly"}), "type", "not a message type"),
    (json.dumps({"action": "play"}), "type", "not a message type"),
    (json.dumps({"type": "control", "action": "jump"}), "action", "not one of"),
    (json.dumps({"type": "control"}), "action", "missing"),
    (json.dumps({"type": "control", "action": "play", "path": "/etc/passwd"}), "path", "not a field"),
    (json.dumps({"type": "speed", "factor": 51}), "factor", "outside 1..50"),
    (json.dumps({"type": "speed", "factor": 0.5}), "factor", "outside 1..50"),
    (json.dumps({"type": "speed", "factor": "10"}), "factor", "must be a number"),
    (json.dumps({"type": "speed", "factor": True}), "factor", "must be a number"),
    ('{"type": "speed", "factor": NaN}', None, "not JSON"),
    ('{"type": "orders", "ordered_depth_ft": 1e999}', "ordered_depth_ft", "finite"),
    (json.dumps({"type": "orders", "ordered_depth_ft": -5}), "ordered_depth_ft", "outside"),
    (json.dumps({"type": "orders"}), None, "at least one"),
    (json.dumps({"type": "weights", "iw1": 2.5}), "iw1", "whole number"),
    (json.dumps({"type": "weights", "iw2": 6}), "iw2", "outside 1..5"),
    (json.dumps({"type": "weights", "error_limiter": 1}), "error_limiter", "true or false"),
    (json.dumps({"type": "manual", "stern_plane_deg": 40}), "stern_plane_deg", "outside -36..36"),
    (json.dumps({"type": "mode", "mode": "auto"}), "mode", "not one of"),
    (json.dumps({"type": "exercise", "name": "../../etc/passwd"}), "name", "not an exercise"),
    (json.dumps({"type": "control", "action": "play", "pad": "x" * 5000}), None, "too big"),
    # huge integers: refused by range, never turned into a float first (which raised OverflowError)
    ('{"type": "speed", "factor": 1%s}' % ("0" * 400), "factor", "a 401-digit integer is outside 1..50"),
    ('{"type": "orders", "ordered_depth_ft": 1%s}' % ("0" * 400), "ordered_depth_ft",
     "a 401-digit integer is outside 0..800"),
    ('{"type": "weights", "iw1": 1%s}' % ("0" * 400), "iw1", "a 401-digit integer is outside 1..5"),
    ('{"type": "orders", "ordered_depth_ft": -1%s}' % ("0" * 400), "ordered_depth_ft", "a 401-digit integer"),
    # the gain source: a fixed parameter of the controller, one of two names
    (json.dumps({"type": "gains", "gain_source": "kalman"}), "gain_source", "'kalman' is not one of table, computed"),
    (json.dumps({"type": "gains", "gain_source": True}), "gain_source", "True is not one of table, computed"),
    (json.dumps({"type": "gains"}), "gain_source", "missing"),
    (json.dumps({"type": "gains", "gain_source": "computed", "iw1": 3}), "iw1", "not a field"),
]


def test_bad_messages_get_an_error_naming_the_field_and_the_session_goes_on(served, caplog):
    async def go():
        async with websockets.connect(served.ws) as ws:
            await recv(ws, "hello")
            await recv(ws)
            for text, field, words in BAD:
                answer = await reply(ws, text)
                assert answer["type"] == "error", text
                assert answer["field"] == field and words in answer["message"], (text, answer)
                assert len(answer["message"]) < 200, answer   # a quote is bounded, whatever was sent
            await ws.send(b"\x00\x01binary")
            assert "binary" in (await recv(ws, "error"))["message"]
            stepped = await reply(ws, {"type": "control", "action": "step"})   # still alive
            assert stepped["samples"][0]["t_s"] == H
    with caplog.at_level("WARNING", logger="orchestrator.trainer"):
        talk(go())
    refused = [r for r in caplog.records if "refused a message" in r.getMessage()]
    assert len(refused) == len(BAD) + 1


def test_the_size_limit_counts_bytes_and_says_so():
    from orchestrator.trainer import protocol
    types = protocol.schema(36.0)
    # 2100 two-byte characters: 2,1xx characters but over 4 KiB of UTF-8
    text = json.dumps({"type": "control", "action": "play", "pad": "\u00e9" * 2100}, ensure_ascii=False)
    assert len(text) < protocol.MAX_FRAME_BYTES < len(text.encode())
    with pytest.raises(protocol.Refused) as refused:
        protocol.parse(text, types)
    assert refused.value.message == (f"message too big ({len(text.encode())} bytes of UTF-8; "
                                     f"at most {protocol.MAX_FRAME_BYTES} bytes)")
    # and a frame of as many bytes as the limit allows is read
    fits = json.dumps({"type": "control", "action": "play"})
    fits = fits[:-1] + " " * (protocol.MAX_FRAME_BYTES - len(fits)) + "}"
    assert protocol.parse(fits, types).fields == {"action": "play"}


def test_a_frame_beyond_uvicorns_limit_closes_the_connection_and_frees_the_session(served):
    async def go():
        async with websockets.connect(served.ws, max_size=None) as ws:
            await recv(ws, "hello")
            await ws.send("x" * (2 << 20))     # 2 MiB: over WS_MAX_BYTES
            with pytest.raises(websockets.ConnectionClosed) as closed:
                while True:
                    await ws.recv()
            assert closed.value.rcvd.code == 1009     # message too big
        deadline = time.monotonic() + 10
        while served.trainer.sessions:
            assert time.monotonic() < deadline
            await asyncio.sleep(0.02)
    talk(go())
    assert served.trainer.freed == 1


def test_the_session_limit_refuses_one_more_with_a_reason(served):
    async def go():
        async with websockets.connect(served.ws) as a, websockets.connect(served.ws) as b:
            await recv(a, "hello")
            await recv(b, "hello")
            assert len(served.trainer.sessions) == 2
            async with websockets.connect(served.ws) as c:
                with pytest.raises(websockets.ConnectionClosed) as closed:
                    await c.recv()
            assert closed.value.rcvd.code == CLOSE_FULL and "full: 2 sessions" in closed.value.rcvd.reason
            await reply(a, {"type": "control", "action": "step"})   # the others go on
        deadline = time.monotonic() + 10
        while served.trainer.sessions:
            assert time.monotonic() < deadline
            await asyncio.sleep(0.02)
        async with websockets.connect(served.ws) as d:   # slots freed: a new one is taken
            await recv(d, "hello")
    talk(go())


def test_closing_the_socket_frees_the_sessions_fmus(served):
    async def go():
        async with websockets.connect(served.ws) as ws:
            hello = await recv(ws, "hello")
            session = served.trainer.sessions[hello["session"]].session
            unpacked = [Path(session.plant._unzip), Path(session.controller._unzip)]
            assert all(p.is_dir() for p in unpacked)
            await ws.send(json.dumps({"type": "speed", "factor": 50}))
            await ws.send(json.dumps({"type": "control", "action": "play"}))
            await recv(ws)
        deadline = time.monotonic() + 10
        while served.trainer.sessions:
            assert time.monotonic() < deadline, "the closed tab's session is still registered"
            await asyncio.sleep(0.02)
        return session, unpacked
    session, unpacked = talk(go())
    assert session.closed and session.plant._fmu is None and session.controller._fmu is None
    assert not any(p.exists() for p in unpacked)   # FmuInstance.close removed the unpacked FMUs
    assert served.trainer.freed == 1


@pytest.mark.parametrize("bound, code, reason", [("idle_s", CLOSE_IDLE, "no message for 0.5 s"),
                                                  ("lifetime_s", CLOSE_LIFETIME, "lifetime of 0.5 s")])
def test_an_idle_or_old_session_is_closed_and_freed(pair, bound, code, reason):
    served = Served(Trainer(*pair, **{bound: 0.5}))
    try:
        async def go():
            async with websockets.connect(served.ws) as ws:
                await recv(ws, "hello")
                start = time.monotonic()
                with pytest.raises(websockets.ConnectionClosed) as closed:
                    while True:
                        await ws.recv()
                return closed.value.rcvd, time.monotonic() - start
        rcvd, after = talk(go())
        assert rcvd.code == code and reason in rcvd.reason
        assert 0.4 < after < 10
        deadline = time.monotonic() + 10
        while served.trainer.sessions:
            assert time.monotonic() < deadline
            time.sleep(0.02)
        assert served.trainer.freed == 1
    finally:
        served.stop()


def test_a_running_session_is_not_idle(pair):
    """Only a stopped session without messages is idle: one playing on unattended is left running until
    its run ends, then closed."""
    served = Served(Trainer(*pair, idle_s=0.5))
    try:
        async def go():
            async with websockets.connect(served.ws) as ws:
                await recv(ws, "hello")
                await reply(ws, {"type": "speed", "factor": 50})
                await reply(ws, {"type": "control", "action": "play"})
                start = time.monotonic()
                frames = 0
                while time.monotonic() - start < 1.5:   # three idle periods: still open
                    frames += (await recv(ws))["type"] == "frame"
                await reply(ws, {"type": "control", "action": "pause"})
                with pytest.raises(websockets.ConnectionClosed) as closed:
                    while True:
                        await ws.recv()
                return frames, closed.value.rcvd
        frames, rcvd = talk(go())
        assert frames > 10 and rcvd.code == CLOSE_IDLE
    finally:
        served.stop()


def test_the_boat_at_t0_comes_with_the_hello_a_reset_and_an_exercise(served, pair):
    async def go():
        async with websockets.connect(served.ws) as ws:
            await recv(ws, "hello")
            first = await recv(ws)
            await reply(ws, {"type": "control", "action": "step"})
            reset = await reply(ws, {"type": "control", "action": "reset"})
            exercise = await reply(ws, {"type": "exercise", "name": "depth-60ft"})
            return first, reset, exercise
    first, reset, exercise = talk(go())
    for frame in (first, reset, exercise):
        assert [s["t_s"] for s in frame["samples"]] == [0.0], frame
        assert frame["samples"][0]["depth_ft"] is not None and frame["samples"][0]["cycles"] is not None
    assert first["samples"][0]["depth_ft"] == pytest.approx(100.0)   # free play starts trimmed at 100 ft


def test_the_csv_is_orchestrator_runs_format_and_unknown_ids_are_404(served, pair):
    async def go():
        async with websockets.connect(served.ws) as ws:
            hello = await recv(ws, "hello")
            await recv(ws)
            await reply(ws, {"type": "orders", "ordered_depth_ft": 120.0})
            for _ in range(4):
                await reply(ws, {"type": "control", "action": "step"})
            async with httpx.AsyncClient(base_url=served.http) as client:
                got = await client.get(f"/session/{hello['session']}.csv")
                # then an exercise (paused after 2 steps) and free play again (1 step): three parts
                await reply(ws, {"type": "exercise", "name": "turn"})
                await reply(ws, {"type": "control", "action": "pause"})
                t = (await reply(ws, {"type": "control", "action": "step"}))["status"]["t_s"]
                await reply(ws, {"type": "control", "action": "step"})
                await reply(ws, {"type": "exercise", "name": None})
                await reply(ws, {"type": "control", "action": "step"})
                whole = await client.get(f"/session/{hello['session']}.csv")
                missing = [await client.get(f"/session/{'0' * 32}.csv"),
                           await client.get("/session/..%2F..%2Fetc%2Fpasswd.csv"),
                           await client.get("/session/%2Fetc%2Fpasswd.csv")]
                page = await client.get("/")
            return hello, got, missing, page, whole, t
    hello, got, missing, page, whole, t_exercise = talk(go())
    assert got.status_code == 200 and got.headers["content-type"].startswith("text/csv")
    assert got.headers["content-disposition"] == f'attachment; filename="{hello["csv_name"]}"'
    rows = list(csv.reader(io.StringIO(got.text)))
    reference = list(csv.reader(io.StringIO(csv_text(run(trim_scenario(duration=2.0), *pair)))))
    # the columns and units of `orchestrator run`, then which part, the session's time and the alarms
    assert rows[0] == reference[0] + ["part", "session_time", "alarms", "casualties"]
    assert rows[1] == reference[1] + ["", "s", "", ""]
    assert len(rows) == 2 + 5                   # t = 0 and four steps
    assert [float(r[0]) for r in rows[2:]] == [0.0, 0.5, 1.0, 1.5, 2.0]
    ordered = rows[0].index("ordered_depth[ft]")
    assert float(rows[-1][ordered]) == pytest.approx(120.0)   # the order as delivered
    assert {r[-4] for r in rows[2:]} == {"1 free play"} and {r[-2] for r in rows[2:]} == {""}
    # the whole session: every part in order, its own time from 0, the session's time running on
    parts = list(csv.reader(io.StringIO(whole.text)))[2:]
    labels = [r[-4] for r in parts]
    assert sorted(set(labels), key=labels.index) == ["1 free play", "2 exercise turn", "3 free play"]
    assert labels == sorted(labels)             # one block per part, in order
    session_time = 0.0
    for label in ("1 free play", "2 exercise turn", "3 free play"):
        own = [r for r in parts if r[-4] == label]
        assert [float(r[0]) for r in own] == [H * i for i in range(len(own))], label
        assert [float(r[-3]) for r in own] == [session_time + H * i for i in range(len(own))], label
        session_time += H * (len(own) - 1)
    assert len([r for r in parts if r[-4] == "2 exercise turn"]) >= 3 and t_exercise >= H
    assert len([r for r in parts if r[-4] == "3 free play"]) == 2
    assert all(r.status_code == 404 for r in missing)
    assert page.status_code == 200 and "text/html" in page.headers["content-type"]


def test_an_exercise_over_the_socket_ends_with_both_scores(served):
    async def go():
        async with websockets.connect(served.ws) as ws:
            await recv(ws, "hello")
            await recv(ws)
            await ws.send(json.dumps({"type": "speed", "factor": 50}))
            await ws.send(json.dumps({"type": "exercise", "name": "turn"}))
            while True:
                status = (await recv(ws))["status"]
                if status["exercise"] and status["exercise"]["done"] and status["exercise"]["autopilot_score"]:
                    return status
    status = talk(go())
    done = status["exercise"]
    assert done["name"] == "turn" and done["elapsed_s"] == 300.0 and not status["running"]
    assert done["score"] == done["autopilot_score"]       # autopilot mode: the trainee is the autopilot
    assert set(done["score"]) == {"settle_time_s", "overshoot_ft", "plane_activity_deg_s", "total"}


# ---------------------------------------------------------------- the command
def _env():
    return {**os.environ, "PYTHONPATH": str(ROOT)}


def test_the_command_refuses_bad_arguments_with_exit_2(tmp_path, pair):
    taken = listen("127.0.0.1", 0)
    with listen("127.0.0.1", 0) as probe:
        free_port = probe.getsockname()[1]
    not_a_folder = tmp_path / "a-file"
    not_a_folder.write_text("results cannot go under a file")
    for args, words in ((["--port", "70000"], "--port"), (["--port", "http"], "--port"),
                        (["--port", str(taken.getsockname()[1]), "--plant", str(pair[0]), "--controller",
                          str(pair[1])], "Address already in use"),
                        (["--plant", str(tmp_path / "none.fmu")], "--plant"),
                        (["--plant", str(pair[0]), "--controller", str(pair[0])], "controller"),
                        (["--max-sessions", "0"], "--max-sessions"),
                        (["--port", str(free_port), "--plant", str(pair[0]), "--controller", str(pair[1]),
                          "--out", str(not_a_folder)], "--out")):
        done = subprocess.run([sys.executable, "-m", "orchestrator", "trainer", *args], cwd=ROOT, env=_env(),
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 2, (args, done.stderr)
        assert words in done.stderr and len(done.stderr.strip().splitlines()) == 1, done.stderr
    taken.close()


def test_the_command_prints_the_address_and_ctrl_c_frees_every_session(pair):
    holder = listen("127.0.0.1", 0)
    port = holder.getsockname()[1]
    holder.close()
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator", "trainer", "--port", str(port),
                             "--plant", str(pair[0]), "--controller", str(pair[1])],
                            cwd=ROOT, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert f"http://127.0.0.1:{port}/" in line

        async def go():
            async with websockets.connect(f"ws://127.0.0.1:{port}/ws") as ws:
                await recv(ws, "hello")
                await ws.send(json.dumps({"type": "control", "action": "play"}))
                await recv(ws)
                proc.send_signal(signal.SIGINT)
                with pytest.raises(websockets.ConnectionClosed):
                    while True:
                        await ws.recv()
        talk(go())
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert "stopped; 1 sessions closed, their FMUs freed" in out
    assert "Traceback" not in err


def _with_start_values(fmu: Path, out: Path, starts: dict[str, str]) -> Path:
    """A copy of `fmu` whose model description declares other start values for the named variables."""
    import re
    import zipfile
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for entry in src.infolist():
            data = src.read(entry)
            if entry.filename == "modelDescription.xml":
                text = data.decode()
                for name, start in starts.items():
                    text, n = re.subn(rf'(<ScalarVariable name="{name}"[^>]*>\s*<\w+ start=")[^"]*"',
                                      rf'\g<1>{start}"', text)
                    assert n == 1, name
                data = text.encode()
            dst.writestr(entry, data)
    return out


def test_the_page_limits_are_those_of_the_plant_fmu_served(pair, tmp_path):
    """The plant's start values where it gives them (plane_limit 0.25 rad), its vehicle file's otherwise
    (the SDV's 40 deg/s rates and no dead zone, read from the FMU's resources), never the default boat's."""
    from orchestrator.trainer.limits import served_limits
    limits = served_limits(pair[0]).hello()
    assert limits == {"plane_limit_deg": pytest.approx(36.0), "plane_rate_deg_s": pytest.approx(10.0),
                      "rudder_rate_deg_s": pytest.approx(5.0), "dead_zone_deg": pytest.approx(0.5)}
    other = _with_start_values(pair[0], tmp_path / "SubmarinePlant.fmu",
                               {"vehicle": "healey-lienard-sdv", "plane_limit": "0.25"})
    trainer = Trainer(other, pair[1])
    assert trainer.limits["plane_limit_deg"] == pytest.approx(0.25 * 180 / math.pi)
    assert trainer.limits["plane_rate_deg_s"] == pytest.approx(40.0)
    assert trainer.limits["rudder_rate_deg_s"] == pytest.approx(40.0)
    assert trainer.limits["dead_zone_deg"] == 0.0
    assert trainer.schema["manual"]["stern_plane_deg"][0]("stern_plane_deg", 14.0) == 14.0
    with pytest.raises(ValueError, match="stern_plane_deg"):
        trainer.schema["manual"]["stern_plane_deg"][0]("stern_plane_deg", 15.0)
    trainer.scores.close()


def test_a_plant_declaring_no_limits_gets_the_default_vehicles(foreign_plant_fmu):
    """VendorSubmarine names neither plane_limit nor vehicle: the page falls back to hypothetical-sub's."""
    from orchestrator.trainer.limits import served_limits
    from plant_fmu.vehicle import load_vehicle
    boat = load_vehicle()
    limits = served_limits(foreign_plant_fmu)
    assert (limits.plane_limit, limits.plane_rate, limits.rudder_rate, limits.dead_zone) == \
        (boat.plane_limit, boat.stern_plane_rate, boat.rudder_rate, boat.dead_zone)


# ---------------------------------------------------------------- alarms and the loss of the boat
TEST_DEPTH_FT, COLLAPSE_DEPTH_FT, SAIL_FT = 1300.0, 1950.0, 38.45   # hypothetical-sub.toml [limits], [body]


def _judged_session(pair):
    from fmu_common.units import DEG
    from orchestrator.trainer.alarms import Judge
    from orchestrator.trainer.limits import served_depth_limits, served_limits
    depths, actuators = served_depth_limits(pair[0]), served_limits(pair[0])
    assert (depths.test_depth_ft, depths.collapse_depth_ft, depths.sail_height_ft) == pytest.approx(
        (TEST_DEPTH_FT, COLLAPSE_DEPTH_FT, SAIL_FT))
    return Session(*pair, judge=Judge(depths, actuators.plane_limit / DEG, actuators.dead_zone / DEG))


def test_a_dive_raises_its_alarms_and_collapse_depth_loses_the_boat_and_fails_the_exercise(pair):
    session = _judged_session(pair)
    try:
        exercise = exercises.EXERCISES["depth-60ft"]
        attempt = exercises.Attempt(exercise, None)
        session.set_mode("manual")
        session.set_commands(stern_plane_deg=36.0)          # full dive, and held there
        session.start_exercise(attempt, exercise.scenario(session.scenario, False))
        session.pause()
        samples = []
        while len(samples) < 1000 and (step := session.single_step()):
            samples += step
        last = samples[-1]
        for s in samples:    # each alarm exactly where the vehicle's numbers put it
            depth, pitch, on = s["depth_ft"], abs(s["pitch_deg"]), set(s["alarms"])
            assert ("test-depth" in on) == (TEST_DEPTH_FT < depth <= COLLAPSE_DEPTH_FT), s
            assert ("collapse" in on) == (depth > COLLAPSE_DEPTH_FT), s
            assert ("pitch-20" in on) == (20 < pitch <= 30) and ("pitch-30" in on) == (pitch > 30), s
            assert ("stern-plane-limit" in on) == (s["stern_plane_deg"] >= 35.5), s   # 36 less the dead zone
        assert {"pitch-20", "pitch-30", "stern-plane-limit", "test-depth"} <= {a for s in samples for a in s["alarms"]}
        # lost at the first sample below collapse depth: the run stops there and cannot go on
        assert last["depth_ft"] > COLLAPSE_DEPTH_FT >= samples[-2]["depth_ft"]
        assert session.lost == {"reason": "below collapse depth", "t_s": last["t_s"]}
        assert last["t_s"] < exercise.duration_s
        session.play()
        assert not session.running and session.single_step() == [] and session.advance(10) == []
        assert attempt.done and attempt.score is None
        assert attempt.failed == f"the boat went below collapse depth at {last['t_s']:.1f} s"
        assert session.status()["lost"] == session.lost
        # the CSV says when each alarm was on
        rows = [r for r in csv.reader(io.StringIO(session.csv())) if r[-4] == "2 exercise depth-60ft"]
        assert [r[-2].split() for r in rows[1:]] == [s["alarms"] for s in samples]
        assert float(rows[-1][0]) == last["t_s"] and "collapse" in rows[-1][-2].split()
        # a reset starts the attempt again, the boat trimmed and no alarm on
        session.start(session.scenario)
        assert session.lost is None and session.sample()["alarms"] == [] and session.exercise.failed is None
    finally:
        session.close()


def test_surfacing_slowly_raises_broaching_and_low_speed(pair):
    session = _judged_session(pair)
    try:
        session.set_mode("manual")
        session.set_commands(stern_plane_deg=-20.0, command_speed_ftps=0.0)   # rise, the engine stopped
        samples = []
        while len(samples) < 1200 and (step := session.single_step()):
            samples += step
        for s in samples:
            on = set(s["alarms"])
            sail_top_ft = s["depth_ft"] - SAIL_FT            # below the surface: positive
            assert ("broach" in on) == (sail_top_ft < -(s["wave_elevation_ft"] or 0.0)), s
            assert ("low-speed" in on) == (s["speed_ftps"] < 5 * KNOT / FT), s   # under 5 kn
        seen = {a for s in samples for a in s["alarms"]}
        assert {"broach", "low-speed"} <= seen
    finally:
        session.close()


def test_finished_attempts_are_kept_per_trainee_and_listed(pair, tmp_path):
    served = Served(Trainer(*pair, max_sessions=2, results=tmp_path / "results.sqlite"))
    try:
        async def go():
            async with websockets.connect(served.ws) as ws:
                await recv(ws, "hello")
                await recv(ws)
                refused = await reply(ws, {"type": "trainee", "name": "x\u0007"})
                signed = await reply(ws, {"type": "trainee", "name": "  Ada <b>  "})
                await ws.send(json.dumps({"type": "speed", "factor": 50}))
                await ws.send(json.dumps({"type": "exercise", "name": "turn"}))
                while not ((await recv(ws))["status"]["exercise"] or {}).get("done"):
                    pass
            async with httpx.AsyncClient(base_url=served.http) as client:
                return refused, signed, await client.get("/results"), await client.get("/results?trainee=Ada <b>"), \
                    await client.get("/results?trainee=nobody")
        refused, signed, listing, hers, nobody = talk(go())
    finally:
        served.stop()
    assert refused["field"] == "name" and "control character" in refused["message"]
    assert signed["status"]["trainee"] == "Ada <b>"
    from orchestrator.trainer.results import Results
    rows = Results(tmp_path / "results.sqlite").rows()
    assert len(rows) == 1
    row = rows[0]
    assert (row["trainee"], row["exercise"], row["failed"]) == ("Ada <b>", "turn", None)
    assert row["total_points"] > 0 and row["session"]
    assert listing.status_code == 200 and "Ada &lt;b&gt;" in listing.text and "<b>" not in listing.text
    assert "turn" in hers.text and "Ada &lt;b&gt;" in hers.text
    assert "<tbody></tbody>" in nobody.text


# ---------------------------------------------------------------- the instructor
def test_the_instructor_needs_the_token_and_injects_a_casualty_and_ends_a_session(served):
    trainer = served.trainer
    # offered: the plant's inputs the controller does not feed
    assert [c["name"] for c in trainer.casualties] == OFFERED

    async def go():
        async with httpx.AsyncClient(base_url=served.http) as client:
            pages = [await client.get("/instructor"), await client.get("/instructor?token=wrong"),
                     await client.get(f"/instructor?token={trainer.token}")]
        refused = []
        for query in ("", "?token=wrong"):
            with pytest.raises(websockets.exceptions.InvalidStatus) as no:
                async with websockets.connect(served.ws.replace("/ws", "/instructor/ws") + query):
                    pass
            refused.append(no.value.response.status_code)
        async with websockets.connect(served.ws) as trainee, \
                websockets.connect(served.ws.replace("/ws", f"/instructor/ws?token={trainer.token}")) as desk:
            hello = await recv(trainee, "hello")
            await recv(trainee)
            session = hello["session"]
            assert [c["name"] for c in (await recv(desk, "hello"))["casualties"]] == OFFERED
            while not (listed := (await recv(desk, "sessions"))["sessions"]):
                pass   # sent before the trainee's session was made
            assert [s["session"] for s in listed] == [session]
            assert listed[0]["sample"]["depth_ft"] == pytest.approx(100.0)
            await desk.send(json.dumps({"type": "inject", "session": session, "input": "rudder_order", "value": 1}))
            unknown = await recv(desk, "error")
            await desk.send(json.dumps({"type": "inject", "session": session, "input": "command_speed",
                                        "value": 0.0, "at_s": 5.0}))
            await recv(desk, "done")
            speeds = []
            for _ in range(60):
                speeds.append((await reply(trainee, {"type": "control", "action": "step"}))["samples"][0])
                if len(speeds) == 20:   # the trainee orders full speed: the casualty holds
                    await reply(trainee, {"type": "manual", "command_speed_ftps": 40.0})
            status = (await reply(trainee, {"type": "control", "action": "pause"}))["status"]
            async with httpx.AsyncClient(base_url=served.http) as client:
                record = list(csv.reader(io.StringIO((await client.get(f"/session/{session}.csv")).text)))
            await desk.send(json.dumps({"type": "end", "session": session}))
            with pytest.raises(websockets.exceptions.ConnectionClosed) as ended:
                while True:
                    await trainee.recv()
            return pages, refused, unknown, speeds, status, ended.value.rcvd, record
    pages, refused, unknown, speeds, status, closed, record = talk(go())
    # the CSV says over which steps the casualty was held: from the one that ends at 5.5 s on
    assert [(float(r[0]), r[-1]) for r in record[2:] if r[-1]][0] == (5.5, "command_speed=0.0")
    assert all(r[-1] == "command_speed=0.0" for r in record[2:] if float(r[0]) > 5.0)
    assert [p.status_code for p in pages] == [403, 403, 200] and "Instructor" in pages[2].text
    assert refused == [403, 403]
    assert unknown["field"] == "input" and f"offered: {', '.join(OFFERED)}" in unknown["message"]
    assert status["casualties"] == [{"input": "command_speed", "value": 0.0}]
    # the speed holds until 5 s, then falls, and the trainee's order at 10 s does not bring it back
    before = [s["speed_ftps"] for s in speeds if s["t_s"] <= 5.0]
    after = [s["speed_ftps"] for s in speeds if s["t_s"] > 6.0]
    assert max(before) - min(before) < 0.01 and after == sorted(after, reverse=True) and after[-1] < before[0] - 1
    assert (closed.code, closed.reason) == (4003, "session ended by the instructor")


def test_the_trainee_switches_the_heading_autopilot_and_the_trim_loop_mid_run(pair):
    """Off (free play), the trainee's rudder steers although the 8080's rudder output is wired; switched on
    with an ordered heading, the 8080 turns the boat there; the sample carries the tanks and pump orders."""
    session = Session(*pair)
    try:
        session.set_commands(rudder_deg=10.0)
        first = [session.single_step()[0] for _ in range(10)][-1]
        assert first["heading_autopilot"] is False and first["trim_control"] is False
        assert first["rudder_deg"] == pytest.approx(10.0, abs=0.6)     # 5 deg/s, 5 s: at the order (dead zone)
        assert (first["forward_trim_tank_t"], first["after_trim_tank_t"], first["auxiliary_tank_t"]) == (35.0, 35.0, 70.0)
        assert first["trim_pump_order"] == first["ballast_pump_order"] == 0.0
        heading_then = first["heading_deg"]
        session.set_laws(heading_autopilot=True, trim_control=True, ordered_heading_deg=-20.0)
        later = [session.single_step()[0] for _ in range(120)]
        assert later[-1]["heading_autopilot"] is True and later[-1]["ordered_heading_deg"] == -20.0
        # the 8080 steers (its order in the sample, not the trainee's 10 deg) and holds the order within 1 deg
        assert any(abs(s["rudder_order_deg"] - 10.0) > 1.0 for s in later)
        assert heading_then > -1.0 and abs(later[-1]["heading_deg"] - (-20.0)) < 1.0
        session.set_laws(heading_autopilot=False)
        back = [session.single_step()[0] for _ in range(20)][-1]
        assert back["rudder_deg"] == pytest.approx(10.0, abs=0.6)      # the trainee's rudder again
        assert session.status()["mode"] == "autopilot"
        assert len(session.csv().splitlines()) == 2 + 1 + 10 + 120 + 20   # header, units, t = 0, the steps
    finally:
        session.close()


# ---------------------------------------------------------------- the gain computer (issue 21)
def _gain_sample(session, n):
    return [session.single_step()[0] for _ in range(n)]


def test_a_computed_gains_session_shows_the_gain_computer_solving_and_posting(pair):
    """Switched to computed gains the run starts again at t = 0; the second 8080 solves from the first
    pass and posts a set, whose gains the sample carries as the FMU outputs them (the same as a headless
    run of the scenario); a weight change makes it busy again while the planes keep the old set, and the new
    set arrives later, its post time its start plus its T-states at 2 MHz."""
    session = Session(*pair)
    try:
        table = _gain_sample(session, 3)[-1]
        assert session.status()["gain_source"] == "table"
        assert (table["gain_computer_busy"], table["gain_solutions"], table["gains"]) == (False, 0, None)
        [at_zero] = session.apply("gains", {"gain_source": "computed"}, None)
        assert at_zero["t_s"] == 0.0 and session.stepper.time == 0.0 and session.status()["gain_source"] == "computed"
        assert session.status()["part"] == "2 free play"           # a new start: a new part of the record
        samples = _gain_sample(session, 6)
        first = next(s for s in samples if s["gain_solutions"] == 1)
        assert samples[0]["gain_computer_busy"] and samples[0]["gain_solving_since_s"] == 0.0
        assert all(s["gains"] is None for s in samples[:samples.index(first)])
        # posted at its start (t = 0) + its T-states at 2 MHz, and first used by the next pass after that
        assert first["gain_solution_s"] == first["gain_solution_cycles"] / 2e6 == first["gain_posted_s"]
        assert first["t_s"] - 2 * H < first["gain_posted_s"] <= first["t_s"] - H
        headless = run(replace(free_play(), duration=first["t_s"],
                               controller_parameters={"gain_source": "computed"}), *pair)
        assert first["gains"] == {plane: [float(headless[f"controller.gain_{plane}_{i}"][-1]) for i in range(1, 5)]
                                  for plane in ("stern", "bow")}
        assert first["gain_solution_cycles"] == int(headless["controller.gain_solution_cycles"][-1])
        session.set_commands(iw1=5)                                 # the weight change, before the next pass
        changed_at = session.stepper.time
        after = _gain_sample(session, 8)
        assert after[0]["gain_computer_busy"] and after[0]["gain_solving_since_s"] == changed_at
        new = next(s for s in after if s["gain_solutions"] == 2)
        solving = after[:after.index(new)]
        assert len(solving) >= 2 and all(s["gains"] == first["gains"] for s in solving)   # the old set meanwhile
        assert new["gains"] != first["gains"]
        assert new["gain_posted_s"] == changed_at + new["gain_solution_cycles"] / 2e6
        assert new["gain_posted_s"] - changed_at > H                 # seconds later, not at the next pass
        [again] = session.apply("gains", {"gain_source": "table"}, None)
        assert again["t_s"] == 0.0 and again["gains"] is None and session.status()["gain_source"] == "table"
    finally:
        session.close()


def test_the_hello_offers_the_gain_computer_and_the_switch_answers_with_the_boat_at_t0(served):
    async def go():
        async with websockets.connect(served.ws) as ws:
            hello = await recv(ws, "hello")
            assert hello["gain_computer"] == {"clock_hz": 2e6}
            await recv(ws)
            await reply(ws, {"type": "control", "action": "step"})
            answer = await reply(ws, {"type": "gains", "gain_source": "computed"})
            assert answer["reply_to"] == "gains" and answer["status"]["gain_source"] == "computed"
            assert [s["t_s"] for s in answer["samples"]] == [0.0]
            stepped = await reply(ws, {"type": "control", "action": "step"})
            assert stepped["samples"][0]["gain_computer_busy"] is True
    talk(go())


@pytest.mark.parametrize("build", ["pythonfmu", "native"])
def test_a_gain_source_the_controller_refuses_is_refused_naming_it_and_the_session_goes_on(pair, tmp_path, build,
                                                                                         request):
    """A controller on its own ROM (parameter firmware) cannot run computed gains: the switch is refused
    naming gain_source and the controller's reason, and the run starts again with the table. The pythonfmu
    build logs the refusal at initialisation, the native one fails exitInitializationMode: both are seen."""
    import zipfile

    from orchestrator.trainer.protocol import Refused
    controller = pair[1] if build == "pythonfmu" else request.getfixturevalue("native_fmu")
    rom = tmp_path / "controller_thesis.bin"
    with zipfile.ZipFile(controller) as fmu:
        rom.write_bytes(fmu.read("resources/controller_thesis.bin"))
    session = Session(pair[0], controller)
    try:
        session.start(replace(free_play(), controller_parameters={"firmware": str(rom)}))
        session.single_step()
        with pytest.raises(Refused) as refused:
            session.apply("gains", {"gain_source": "computed"}, None)
        assert refused.value.field == "gain_source"
        assert "'firmware'" in refused.value.message and "started again with 'table'" in refused.value.message
        assert session.status()["gain_source"] == "table" and session.stepper.time == 0.0
        assert session.single_step()[0]["gain_solutions"] == 0   # on its own ROM again, stepping
    finally:
        session.close()


def test_a_trainer_started_with_computed_gains_starts_every_session_with_them(pair):
    """`python -m orchestrator trainer --gain-source computed`: a new session's 8080 flies the gain computer's
    gains from its first pass (the trainee may still switch back); a source the trainer does not know is
    refused naming it, before anything is served."""
    with pytest.raises(InputError, match="gain source 'kalman' is none of table, computed"):
        Trainer(*pair, gain_source="kalman")
    s = Served(Trainer(*pair, gain_source="computed"))
    try:
        async def go():
            async with websockets.connect(s.ws) as ws:
                await recv(ws, "hello")
                await recv(ws)
                stepped = await reply(ws, {"type": "control", "action": "step"})
                assert stepped["status"]["gain_source"] == "computed"
                assert stepped["samples"][0]["gain_computer_busy"] is True   # solving from the first pass
        talk(go())
    finally:
        s.stop()


def test_the_trainer_command_refuses_an_unknown_gain_source():
    done = subprocess.run([sys.executable, "-m", "orchestrator", "trainer", "--gain-source", "kalman"],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 2 and "--gain-source" in done.stderr and "'kalman'" in done.stderr
