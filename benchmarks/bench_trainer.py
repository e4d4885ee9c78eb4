"""Does the trainer keep pace? One session at 50x, then four at 10x, against the real server over real WebSockets.

    python benchmarks/bench_trainer.py [--seconds 20] [--plant F] [--controller F] [--sea]

Starts `python -m orchestrator trainer` on a free localhost port (a process of its own, as in use), opens the
sessions, sets the factor, plays for --seconds of wall clock and reads every frame. Per run:

- pace: simulated time reached against factor x wall time since play, as seen by the client: how far behind
  (wall-clock s) in the first and in the last quarter of the run (growing = not keeping pace), and the
  achieved factor over the last half;
- lag_s and slipped_s as the server reports them (docs/trainer.md, STATUS);
- step-to-screen latency: frame arrival at the client minus the sample's `wall_s` (when the server computed
  it), over every sample: median, 95th percentile, max (ms). Client and server share this machine's clock;
- reply: how responsive the event loop stays: the time from a message (an `orders` message every second,
  repeating the order in force) to the frame answering it (ms).

--sea runs the periscope-depth exercise instead of free play (sea state 3 with the pythonfmu plant: the sea
costs the plant most of its step); the exercise is 300 s simulated, so a case ends there if that comes first
(6 s of wall clock at 50x). Not a test: numbers vary with the machine's load.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

import websockets

ROOT = Path(__file__).resolve().parent.parent


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def one_session(url: str, factor: float, seconds: float, sea: bool) -> dict:
    async with websockets.connect(url, max_size=None) as ws:
        hello = json.loads(await ws.recv())
        assert hello["type"] == "hello"
        await ws.send(json.dumps({"type": "speed", "factor": factor}))
        if sea:
            await ws.send(json.dumps({"type": "exercise", "name": "periscope-depth"}))
        else:
            await ws.send(json.dumps({"type": "control", "action": "play"}))
        start = None
        behind, lags, latencies, round_trips = [], [], [], []
        last = None
        asked = None        # monotonic s when the pending probe message went out
        while True:
            message = json.loads(await ws.recv())
            now_wall, now = time.time(), time.monotonic()
            if message["type"] != "frame":
                continue
            if message["reply_to"] == "orders" and asked is not None:
                round_trips.append(now - asked)
                asked = None
            if not message["status"]["running"]:
                if start is not None and message["reply_to"] is None:   # the run reached its end
                    break
                continue
            if asked is None and start is not None and now - start >= len(round_trips) + 0.5:
                # the order it already has: answered with a frame, changes nothing (a speed message would
                # re-anchor the pace)
                await ws.send(json.dumps({"type": "orders", "ordered_depth_ft": 100.0}))
                asked = time.monotonic()
            if start is None:
                start = now
                t0 = message["status"]["t_s"]
            elapsed = now - start
            status = message["status"]
            behind.append((elapsed, elapsed - (status["t_s"] - t0) / factor))
            lags.append(status["lag_s"])
            latencies += [now_wall - s["wall_s"] for s in message["samples"]]
            last = (elapsed, status)
            if elapsed >= seconds:
                break
        await ws.send(json.dumps({"type": "control", "action": "pause"}))
    length = behind[-1][0]    # s of wall clock played (less than `seconds` if the run ended first)
    quarter = [b for e, b in behind if e <= length / 4]
    final = [b for e, b in behind if e >= 3 * length / 4]
    half = [(e, b) for e, b in behind if e >= length / 2]
    (e0, b0), (e1, b1) = half[0], half[-1]
    achieved = factor * (1 - (b1 - b0) / (e1 - e0))
    return {"behind_first_s": statistics.mean(quarter), "behind_last_s": statistics.mean(final),
            "achieved": achieved, "lag_max_s": max(lags), "slipped_s": last[1]["slipped_s"],
            "simulated_s": last[1]["t_s"], "played_s": length, "latencies": latencies, "round_trips": round_trips}


async def run_case(url: str, sessions: int, factor: float, seconds: float, sea: bool) -> list[dict]:
    return await asyncio.gather(*(one_session(url, factor, seconds, sea) for _ in range(sessions)))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="wall-clock s of play per case")
    parser.add_argument("--plant", type=Path, default=ROOT / "fmus" / "SubmarinePlant.fmu")
    parser.add_argument("--controller", type=Path, default=ROOT / "fmus" / "Controller8080.fmu")
    parser.add_argument("--sea", action="store_true", help="the periscope-depth exercise (sea state 3)")
    args = parser.parse_args()
    for p in (args.plant, args.controller):
        if not p.is_file():
            print(f"{p} is missing: run python build.py", file=sys.stderr)
            return 2
    port = free_port()
    server = subprocess.Popen([sys.executable, "-m", "orchestrator", "trainer", "--port", str(port),
                               "--plant", str(args.plant), "--controller", str(args.controller)],
                              cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        server.stdout.readline()   # the address: it listens
        url = f"ws://127.0.0.1:{port}/ws"
        print(f"plant {args.plant.name} ({args.plant.parent.name}/), controller {args.controller.name}; "
              f"{'periscope-depth exercise, sea state 3' if args.sea else 'free play, calm'}; "
              f"{args.seconds:g} s of wall clock per case")
        print(f"{'case':<14} {'session':>7} {'behind first/last quarter (s)':>30} {'achieved':>9} "
              f"{'lag max':>8} {'slipped':>8} {'latency median / p95 / max (ms)':>33} {'reply median / max (ms)':>24} "
              f"{'played':>7}")
        for sessions, factor in ((1, 50.0), (4, 10.0)):
            results = asyncio.run(run_case(url, sessions, factor, args.seconds, args.sea))
            for i, r in enumerate(results):
                lat = sorted(r["latencies"])
                p95 = lat[int(0.95 * (len(lat) - 1))]
                print(f"{f'{sessions} x {factor:g}x':<14} {i + 1:>7} {r['behind_first_s']:>14.3f} / "
                      f"{r['behind_last_s']:<13.3f} {r['achieved']:>8.2f}x {r['lag_max_s']:>7.2f}s "
                      f"{r['slipped_s']:>7.2f}s {1000 * statistics.median(lat):>14.1f} / {1000 * p95:6.1f} / "
                      f"{1000 * lat[-1]:6.1f} {1000 * statistics.median(r['round_trips']):>14.1f} / "
                      f"{1000 * max(r['round_trips']):6.1f} {r['played_s']:>6.1f}s")
            time.sleep(1.0)   # the sessions close and free their FMUs
    finally:
        server.terminate()
        server.wait(timeout=30)
    return 0


if __name__ == "__main__":
    sys.exit(main())
