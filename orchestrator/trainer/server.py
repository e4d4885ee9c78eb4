"""The trainer's web server: a Starlette app served by uvicorn (docs/trainer.md).

Routes: `/` the page, `/static/...` its files (orchestrator/trainer/static), the WebSocket `/ws` (one session
per connection), `GET /session/<id>.csv` (the session's record in the format of `orchestrator run`).

Each session has its own worker thread (a one-thread executor): every FMU call of the session (load, step,
reset, free) runs there, so the event loop only parses, validates and sends, and an instance is never
called from two threads. The pump task asks the thread to advance the simulation to its pace every
FRAME_PERIOD_S and sends what it computed as one frame; client messages are validated on the loop and
applied on the session's thread, between steps.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from starlette.applications import Starlette
from starlette.responses import FileResponse, HTMLResponse, PlainTextResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketDisconnect, WebSocketState

from fmu_common.errors import InputError
from fmu_common.units import DEG
from orchestrator.scenario import Scenario
from orchestrator.trainer import exercises, gain_computer, instructor, protocol
from orchestrator.trainer.alarms import Judge
from orchestrator.trainer.limits import served_depth_limits, served_limits
from orchestrator.trainer.results import Results
from orchestrator.trainer.results import page as results_page
from orchestrator.trainer.session import Session, free_play

log = logging.getLogger("orchestrator.trainer")

STATIC_DIR = Path(__file__).resolve().parent / "static"
FRAME_PERIOD_S = 0.04          # 25 frames per wall-clock second while running
MAX_STEPS_PER_FRAME = 250      # bounds one advance: 5 s of wall clock at 50x
STEP_BUDGET_S = 0.05           # s of stepping per frame at most: samples reach the page within about that
MAX_SESSIONS = 4
LIFETIME_S = 4 * 3600.0        # a session's longest life (wall-clock s)
IDLE_S = 30 * 60.0             # closed after this long without a client message (wall-clock s)
WS_MAX_BYTES = 1 << 20         # uvicorn drops a connection sending a larger frame (protocol refuses > 4 KiB)

CLOSE_FULL = 1013              # WebSocket "try again later": all sessions taken
CLOSE_IDLE = 4001
CLOSE_LIFETIME = 4002
CLOSE_FAILED = 1011            # the simulation failed (an FMU error); the reason says which
CLOSE_ENDED = 4003             # the instructor ended the session
INSTRUCTOR_PERIOD_S = 0.25     # the instructor's page gets every session's state this often (wall-clock s)


@dataclass
class Live:
    """A session and what serves it."""

    session: Session
    executor: ThreadPoolExecutor
    created: float
    last_message: float
    ws: WebSocket | None = None
    tasks: list = field(default_factory=list)

    async def call(self, fn, *args):
        return await asyncio.get_running_loop().run_in_executor(self.executor, fn, *args)


class Trainer:
    """The app's state: the FMU pair, the live sessions and their bounds."""

    def __init__(self, plant_fmu: Path, controller_fmu: Path, max_sessions: int = MAX_SESSIONS,
                 lifetime_s: float = LIFETIME_S, idle_s: float = IDLE_S, clock=time.monotonic,
                 frame_period_s: float = FRAME_PERIOD_S, results: Path | None = None,
                 gain_source: str = "table"):
        # absolute: fmpy changes the process's folder while it loads a binary (fmu_instance._LOADING)
        self.plant_fmu, self.controller_fmu = Path(plant_fmu).resolve(), Path(controller_fmu).resolve()
        self.max_sessions, self.lifetime_s, self.idle_s = max_sessions, lifetime_s, idle_s
        self.clock, self.frame_period_s = clock, frame_period_s
        self.sessions: dict[str, Live] = {}
        self._reserved = 0     # sessions being created (counted against the limit before they exist)
        self.sea = exercises.plant_has_sea(self.plant_fmu)
        actuators = served_limits(self.plant_fmu)
        depths = served_depth_limits(self.plant_fmu)
        self.judge = Judge(depths, actuators.plane_limit / DEG, actuators.dead_zone / DEG)
        self.scores = exercises.AutopilotScores(self.judge)
        self.limits = protocol.limits(actuators, depths)
        self.casualties = instructor.casualty_inputs(self.plant_fmu, self.controller_fmu)
        possible = {c["name"] for c in instructor.named_casualties(self.casualties)}
        # a drill whose casualty this plant cannot suffer is not offered
        self.exercises = {name: e for name, e in exercises.EXERCISES.items()
                          if e.casualty is None or e.casualty in possible}
        self.schema = protocol.schema(actuators.plane_limit / DEG, self.exercises)
        if not any(c["name"] == "main_ballast_blow" for c in self.casualties):
            del self.schema["blow"]   # this plant has no main ballast blow: the message type is unknown
        self.gain_computer = gain_computer.served(self.controller_fmu)   # the hello's; None: no gain computer
        if self.gain_computer is None:
            del self.schema["gains"]  # a controller without gain_source: the message type is unknown
            if gain_source != "table":
                raise InputError(f"gain source {gain_source!r}: the controller {self.controller_fmu.name} has no "
                                 f"parameter {gain_computer.PARAMETER!r}: it flies its own gains only")
        if gain_source not in gain_computer.GAIN_SOURCES:
            raise InputError(f"gain source {gain_source!r} is none of {', '.join(gain_computer.GAIN_SOURCES)}")
        self.gain_source = gain_source   # what a new session starts with; the trainee may switch it
        self.freed = 0         # sessions closed and freed so far
        self.results = None if results is None else Results(results)   # None: results not kept
        self.token = instructor.new_token()

    def hello(self, session: Session) -> dict:
        return {"type": "hello", "session": session.id, "sample_period_s": session.h, "limits": self.limits,
                "blow": "blow" in self.schema,
                "gain_computer": self.gain_computer,
                "exercises": [e.info(self.sea) for e in self.exercises.values()],
                "alarms": self.judge.hello(), "csv_name": csv_name(session.id)}

    # ----- the WebSocket -----
    async def websocket(self, ws: WebSocket) -> None:
        await ws.accept()
        if len(self.sessions) + self._reserved >= self.max_sessions:
            log.warning("refused a session: %d of %d in use", len(self.sessions), self.max_sessions)
            await ws.close(code=CLOSE_FULL, reason=f"the trainer is full: {self.max_sessions} sessions in use; "
                                                   f"try again later")
            return
        self._reserved += 1
        executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="trainer-session")
        loop = asyncio.get_running_loop()
        try:
            session = await loop.run_in_executor(
                executor, lambda: Session(self.plant_fmu, self.controller_fmu, judge=self.judge,
                                          on_result=self._keep_result, gain_source=self.gain_source))
        except Exception as exc:
            self._reserved -= 1
            executor.shutdown(wait=False)
            log.error("cannot start a session: %s", exc)
            await ws.close(code=CLOSE_FAILED, reason=f"cannot start a session: {exc}"[:120])
            return
        now = self.clock()
        live = Live(session, executor, now, now, ws)
        self.sessions[session.id] = live
        self._reserved -= 1
        log.info("session %s opened (%d of %d)", session.id, len(self.sessions), self.max_sessions)
        try:
            await ws.send_text(json.dumps(self.hello(session)))
            await self._frame(ws, live, [await live.call(session.sample)])   # the boat at t = 0
            pump = asyncio.create_task(self._pump(ws, live))
            live.tasks.append(pump)
            await self._receive(ws, live)
        except WebSocketDisconnect:
            pass
        finally:
            await self._free(live)
            if ws.application_state == WebSocketState.CONNECTED and ws.client_state == WebSocketState.CONNECTED:
                with contextlib.suppress(Exception):
                    await ws.close()

    async def _receive(self, ws: WebSocket, live: Live) -> None:
        while True:
            message = await ws.receive()
            if message["type"] == "websocket.disconnect":
                return
            raw = message.get("text")
            if raw is None:
                raw = message.get("bytes") or b""
            live.last_message = self.clock()
            try:
                parsed = protocol.parse(raw, self.schema)
            except protocol.Refused as exc:
                log.warning("session %s: refused a message: %s", live.session.id, exc.message)
                await ws.send_text(json.dumps({"type": "error", "message": exc.message, "field": exc.field}))
                continue
            try:
                samples = await live.call(live.session.apply, parsed.type, parsed.fields, self._prepare_exercise)
            except protocol.Refused as exc:   # refused by an FMU, the session started again as it was
                log.warning("session %s: refused a message: %s", live.session.id, exc.message)
                await ws.send_text(json.dumps({"type": "error", "message": exc.message, "field": exc.field}))
                samples = [await live.call(live.session.sample)]
            except Exception as exc:   # an FMU refused or failed: the session cannot go on
                log.error("session %s stopped: %s", live.session.id, exc)
                await ws.close(code=CLOSE_FAILED, reason=f"simulation stopped: {exc}"[:120])
                return
            await self._frame(ws, live, samples, parsed.type)

    def _keep_result(self, session: Session, attempt: exercises.Attempt) -> None:
        """A finished attempt into the results file (on the session's thread)."""
        if self.results is not None:
            self.results.add(session.trainee, attempt.exercise.name, session.id, attempt.score, attempt.failed,
                             attempt.autopilot_score())

    def _prepare_exercise(self, name: str, gain_source: str = "table") -> tuple[exercises.Attempt, Scenario]:
        """An attempt at exercise `name` (the autopilot's score computed beside it, with the trainee's gain
        source) and its scenario."""
        exercise = exercises.EXERCISES[name]
        scenario = exercise.scenario(free_play(), self.sea)
        if self.gain_computer is not None:
            scenario = gain_computer.configured(scenario, gain_source)
        future = self.scores.get(exercise, scenario, self.plant_fmu, self.controller_fmu)
        return exercises.Attempt(exercise, future), scenario

    async def _pump(self, ws: WebSocket, live: Live) -> None:
        session = live.session
        try:
            while True:
                now = self.clock()
                if now - live.created > self.lifetime_s:
                    await ws.close(code=CLOSE_LIFETIME, reason=f"session lifetime of {self.lifetime_s:g} s reached")
                    return
                # a tab watching a running simulation is not idle: only a stopped one without messages is
                if now - live.last_message > self.idle_s and not session.running:
                    await ws.close(code=CLOSE_IDLE, reason=f"no message for {self.idle_s:g} s: session closed")
                    return
                was_running = session.running
                began = time.perf_counter()
                samples = await live.call(session.advance, MAX_STEPS_PER_FRAME, STEP_BUDGET_S)
                if was_running or samples:
                    await self._frame(ws, live, samples)
                # the rest of the frame period (none when stepping took it all: behind, catch up)
                await asyncio.sleep(max(0.0, self.frame_period_s - (time.perf_counter() - began)))
        except asyncio.CancelledError:
            raise
        except Exception as exc:   # an FMU failed, or the socket went away under us
            log.error("session %s stopped: %s", session.id, exc)
            with contextlib.suppress(Exception):
                await ws.close(code=CLOSE_FAILED, reason=f"simulation stopped: {exc}"[:120])

    async def _frame(self, ws: WebSocket, live: Live, samples: list[dict], reply_to: str | None = None) -> None:
        status = await live.call(live.session.status)
        await ws.send_text(json.dumps({"type": "frame", "samples": samples, "status": status,
                                       "reply_to": reply_to, "sent_s": time.time()}))

    async def _free(self, live: Live) -> None:
        """Stop the session's tasks, free its FMUs on its thread, forget it."""
        for task in live.tasks:
            task.cancel()
        for task in live.tasks:
            with contextlib.suppress(BaseException):
                await task
        with contextlib.suppress(Exception):
            await live.call(live.session.close)
        live.executor.shutdown(wait=True)
        if self.sessions.pop(live.session.id, None) is not None:
            self.freed += 1
            log.info("session %s closed and freed (%d left)", live.session.id, len(self.sessions))

    async def close_all(self) -> None:
        for live in list(self.sessions.values()):
            await self._free(live)
        self.scores.close()

    # ----- the instructor -----
    async def instructor_page(self, request):
        if not instructor.authorised(self.token, request.query_params.get("token")):
            return PlainTextResponse("403: the instructor's page needs the token the server printed at start", 403)
        return FileResponse(STATIC_DIR / "instructor.html", media_type="text/html")

    async def instructor_socket(self, ws: WebSocket) -> None:
        if not instructor.authorised(self.token, ws.query_params.get("token")):
            await ws.close(code=1008)   # before accept: the handshake is answered 403
            return
        await ws.accept()
        await ws.send_text(json.dumps({"type": "hello", "casualties": self.casualties, "limits": self.limits,
                                       "alarms": self.judge.hello(),
                                       "named_casualties": instructor.named_casualties(self.casualties)}))
        sender = asyncio.create_task(self._instructor_updates(ws))
        try:
            while True:
                message = await ws.receive()
                if message["type"] == "websocket.disconnect":
                    return
                try:
                    parsed = instructor.parse(message.get("text"), self.sessions, self.casualties)
                except protocol.Refused as exc:
                    await ws.send_text(json.dumps({"type": "error", "message": exc.message, "field": exc.field}))
                    continue
                live = self.sessions.get(parsed.fields["session"])
                if live is None:
                    continue
                log.info("instructor: %s %s", parsed.type, parsed.fields)
                if parsed.type == "end":
                    if live.ws is not None:
                        with contextlib.suppress(Exception):
                            await live.ws.close(code=CLOSE_ENDED, reason="session ended by the instructor")
                elif parsed.type == "inject":
                    f = parsed.fields
                    await live.call(live.session.inject, f["input"], f["value"], f["at_s"])
                elif parsed.type == "casualty":
                    f = parsed.fields
                    await live.call(live.session.inject_casualty, f["casualty"], f["at_s"])
                else:
                    await live.call(live.session.clear_casualties)
                await ws.send_text(json.dumps({"type": "done", "reply_to": parsed.type}))
        except WebSocketDisconnect:
            pass
        finally:
            sender.cancel()
            with contextlib.suppress(BaseException):
                await sender

    async def _instructor_updates(self, ws: WebSocket) -> None:
        while True:
            listed = []
            for live in list(self.sessions.values()):
                with contextlib.suppress(RuntimeError):   # a session closing meanwhile
                    status = await live.call(live.session.status)
                    listed.append({"session": live.session.id, "status": status, "sample": live.session.last_sample})
            await ws.send_text(json.dumps({"type": "sessions", "sessions": listed, "sent_s": time.time()}))
            await asyncio.sleep(INSTRUCTOR_PERIOD_S)

    # ----- HTTP -----
    async def index(self, request):
        page = STATIC_DIR / "index.html"
        if page.is_file():
            return FileResponse(page, media_type="text/html")
        return HTMLResponse("<!doctype html><title>trainer</title><p>The trainer's page "
                            "(orchestrator/trainer/static/index.html) is not installed; the WebSocket is at /ws.")

    async def results_list(self, request):
        if self.results is None:
            return PlainTextResponse("this trainer keeps no results (started without a results file)", 404)
        trainee = request.query_params.get("trainee")   # a query parameter only, never SQL text
        rows = await asyncio.get_running_loop().run_in_executor(None, self.results.rows, trainee)
        return HTMLResponse(results_page(rows, trainee))

    async def csv(self, request):
        live = self.sessions.get(request.path_params["session"])   # looked up, never used as a path
        if live is None:
            return PlainTextResponse("no such session (a session's CSV lives as long as its page)", 404)
        try:
            text = await live.call(live.session.csv)
        except RuntimeError:   # its thread was shut down meanwhile: the tab has just closed
            return PlainTextResponse("no such session (it has just closed)", 404)
        return Response(text, media_type="text/csv", headers={
            "Content-Disposition": f'attachment; filename="{csv_name(live.session.id)}"'})


def csv_name(session_id: str) -> str:
    """The session CSV's file name: the page shows it, the download is sent under it."""
    return f"trainer-{session_id[:12]}.csv"


def make_app(trainer: Trainer) -> Starlette:
    @contextlib.asynccontextmanager
    async def lifespan(app):
        yield
        await trainer.close_all()

    routes = [Route("/", trainer.index), Route("/session/{session}.csv", trainer.csv),
              Route("/results", trainer.results_list), Route("/instructor", trainer.instructor_page),
              WebSocketRoute("/instructor/ws", trainer.instructor_socket),
              WebSocketRoute("/ws", trainer.websocket),
              Mount("/static", StaticFiles(directory=STATIC_DIR, check_dir=False), name="static")]
    app = Starlette(routes=routes, lifespan=lifespan)
    app.state.trainer = trainer
    return app


def listen(host: str, port: int):
    """A listening socket on host:port, bound before the server starts so that a port in use is a clear
    error (OSError) and clients that connect at once wait in the backlog instead of being refused."""
    import socket
    infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    family, kind, proto, _, address = infos[0]
    sock = socket.socket(family, kind, proto)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
        sock.listen(128)
    except OSError:
        sock.close()
        raise
    return sock


def uvicorn_config(trainer: Trainer):
    """How uvicorn serves the app (the command and the tests alike)."""
    import uvicorn
    return uvicorn.Config(make_app(trainer), log_level="warning", ws_max_size=WS_MAX_BYTES, lifespan="on",
                          timeout_graceful_shutdown=5)


def serve(trainer: Trainer, sock, announce=print) -> None:
    """Serve until SIGINT / SIGTERM; every session is closed and its FMUs freed before this returns."""
    import uvicorn
    logging.basicConfig(level=logging.INFO, format="trainer: %(levelname)s %(message)s")
    host, port = sock.getsockname()[:2]
    shown = f"[{host}]" if ":" in host else host
    announce(f"trainer: open http://{shown}:{port}/ in a browser (Ctrl-C stops; {trainer.max_sessions} "
             f"sessions at most; plant {trainer.plant_fmu}, controller {trainer.controller_fmu})")
    announce(f"instructor: http://{shown}:{port}/instructor?token={trainer.token}")
    if trainer.results is not None:
        announce(f"results: kept in {trainer.results.path}, listed at http://{shown}:{port}/results")
    server = uvicorn.Server(uvicorn_config(trainer))
    try:
        server.run(sockets=[sock])
    except KeyboardInterrupt:   # uvicorn shut down gracefully, then re-raised the SIGINT it caught
        pass
    finally:
        asyncio.run(trainer.close_all())   # anything the lifespan did not reach (idempotent)
        sock.close()
    announce(f"trainer: stopped; {trainer.freed} sessions closed, their FMUs freed")
