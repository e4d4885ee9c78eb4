"""The screenshots of docs/trainer/: the console at 1280x800 in autopilot and in a manual dive with its
alarms, the instructor's page watching that session, the jam-dive drill recovered from the keyboard, and the 8080
panel's gain computer solving after a weight change and posting its new set. Starts the real server on the built FMUs and drives
Debian's Chromium through Playwright, as tests/test_trainer_browser.py does.

    python -m orchestrator.trainer.screenshots [--out docs/trainer] [--plant F] [--controller F]
"""

from __future__ import annotations

import argparse
import re
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--no-first-run"]
CONSOLE = {"width": 1280, "height": 800}
WAIT_MS = 120_000


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "trainer")
    parser.add_argument("--plant", type=Path, default=ROOT / "fmus" / "SubmarinePlant.fmu")
    parser.add_argument("--controller", type=Path, default=ROOT / "fmus" / "Controller8080.fmu")
    args = parser.parse_args(argv)
    from playwright.sync_api import sync_playwright
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with tempfile.TemporaryDirectory(prefix="trainer-shots-") as folder:
        log = Path(folder) / "server.log"
        server = subprocess.Popen(
            [sys.executable, "-m", "orchestrator", "trainer", "--port", str(port), "--plant", str(args.plant),
             "--controller", str(args.controller), "--out", folder], cwd=ROOT, stdout=log.open("w"),
            stderr=subprocess.STDOUT)
        try:
            deadline = time.monotonic() + 60
            while "instructor: " not in log.read_text():
                if server.poll() is not None or time.monotonic() > deadline:
                    raise SystemExit(f"the trainer did not start:\n{log.read_text()}")
                time.sleep(0.1)
            instructor = re.search(r"instructor: (\S+)", log.read_text()).group(1)
            args.out.mkdir(parents=True, exist_ok=True)
            with sync_playwright() as pw:
                browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
                _shoot(browser, f"http://127.0.0.1:{port}/", instructor, args.out)
                _shoot_drill(browser, f"http://127.0.0.1:{port}/", args.out)
                _shoot_gain_computer(browser, f"http://127.0.0.1:{port}/", args.out)
                browser.close()
        finally:
            server.terminate()
            server.wait(timeout=20)
    return 0


def _shoot(browser, url: str, instructor: str, out: Path) -> None:
    page = browser.new_context(viewport=CONSOLE).new_page()
    page.goto(url)
    page.wait_for_function("document.getElementById('time-readout').textContent.endsWith(' s')", timeout=WAIT_MS)
    page.screenshot(path=out / "console-start.png")
    print(out / "console-start.png")
    # autopilot: a 60 ft depth change, at 50x, shot once the boat is within 1 ft of the order
    page.evaluate("window.trainer.send({type: 'speed', factor: 50})")
    page.fill("#ordered-depth", "160")
    page.click("#orders-button")
    page.click("#play-button")
    page.wait_for_function("Math.abs(window.trainer.state.last.depth_ft - 160) < 1", timeout=WAIT_MS)
    page.click("#play-button")
    page.screenshot(path=out / "console-autopilot.png")
    print(out / "console-autopilot.png")
    # manual: full dive on the stern planes, shot once the pitch passes 30 deg (the alarms on)
    page.evaluate("window.trainer.send({type: 'speed', factor: 10})")   # slow enough to stop before collapse
    page.keyboard.press("m")
    page.focus("#stern-order")
    page.keyboard.press("End")
    page.locator("#stern-order").blur()
    page.click("#play-button")
    page.wait_for_function("window.trainer.state.last.alarms.includes('pitch-30')", timeout=WAIT_MS)
    page.click("#play-button")
    page.screenshot(path=out / "console-alarms.png")
    print(out / "console-alarms.png")
    desk = browser.new_context(viewport={"width": 1280, "height": 900}).new_page()
    desk.goto(instructor)
    desk.wait_for_function("!document.getElementById('watched').hidden", timeout=WAIT_MS)
    desk.screenshot(path=out / "instructor.png", full_page=True)
    print(out / "instructor.png")


def _shoot_drill(browser, url: str, out: Path) -> None:
    """The jam-dive drill at 50x: shot once the trainee's recovery (bow planes full rise, all stop, blow;
    keys) has the boat coming up, then again with both scores."""
    page = browser.new_context(viewport=CONSOLE).new_page()
    page.goto(url)
    page.wait_for_function("document.getElementById('time-readout').textContent.endsWith(' s')", timeout=WAIT_MS)
    page.evaluate("window.trainer.send({type: 'speed', factor: 5})")   # slow until the recovery is keyed in
    page.click("#tab-exercises")
    page.select_option("#exercise-select", "drill-jam-dive")
    page.click("#exercise-start")
    page.locator("#exercise-start").blur()
    page.keyboard.press("m")
    page.wait_for_function("window.trainer.state.status.mode === 'manual'", timeout=WAIT_MS)
    page.wait_for_function("(window.trainer.state.status.named_casualties || []).some(c => c.state === 'jammed')",
                           timeout=WAIT_MS)
    page.keyboard.press(" ")   # keyed in paused, as tests/test_trainer_browser.py does: at 50x they come late
    page.wait_for_function("!window.trainer.state.status.running", timeout=WAIT_MS)
    for _ in range(40):
        page.keyboard.press("ArrowUp")
    page.keyboard.press("x")
    page.keyboard.press("b")
    page.wait_for_function("document.getElementById('speed-order-value').textContent === '0.0 ft/s'", timeout=WAIT_MS)
    page.evaluate("window.trainer.send({type: 'speed', factor: 50})")
    page.keyboard.press(" ")
    page.wait_for_function("window.trainer.state.last.t_s > 60", timeout=WAIT_MS)
    page.click("#play-button")
    page.screenshot(path=out / "drill-jam-dive.png")
    print(out / "drill-jam-dive.png")
    page.click("#play-button")
    page.wait_for_function("(e => e && e.done && e.autopilot_score)(window.trainer.state.status.exercise)",
                           timeout=WAIT_MS)
    page.screenshot(path=out / "drill-jam-dive-score.png")
    print(out / "drill-jam-dive-score.png")


def _shoot_gain_computer(browser, url: str, out: Path) -> None:
    """Computed gains, stepped: iw1 3 -> 5 after the first set is posted, shot while the gain computer
    solves (the planes on the old set) and again once the new set is posted."""
    page = browser.new_context(viewport=CONSOLE).new_page()
    page.goto(url)
    page.wait_for_function("document.getElementById('time-readout').textContent.endsWith(' s')", timeout=WAIT_MS)
    page.click("#tab-autopilot")
    page.check("#gain-source-computed")
    page.wait_for_function("window.trainer.state.status.gain_source === 'computed'", timeout=WAIT_MS)
    step = "#step-button"
    while not page.evaluate("(window.trainer.state.last || {}).gain_solutions >= 1"):
        page.click(step)
        page.wait_for_timeout(50)
    for _ in range(4):   # a few seconds on the first set
        page.click(step)
    page.wait_for_function("window.trainer.state.last.t_s >= 3", timeout=WAIT_MS)
    page.click("#tab-weights")
    page.fill("#iw1", "5")
    page.click("#weights-button")
    page.wait_for_function("window.trainer.state.status.weights.iw1 === 5", timeout=WAIT_MS)
    page.click("#tab-autopilot")
    page.click(step)
    page.wait_for_function("window.trainer.state.last.gain_computer_busy", timeout=WAIT_MS)
    page.click(step)
    page.wait_for_function("window.trainer.state.last.t_s >= 4.5", timeout=WAIT_MS)
    page.screenshot(path=out / "gain-computer-busy.png")
    print(out / "gain-computer-busy.png")
    while not page.evaluate("window.trainer.state.last.gain_solutions >= 2"):
        page.click(step)
        page.wait_for_timeout(50)
    page.screenshot(path=out / "gain-computer-posted.png")
    print(out / "gain-computer-posted.png")


if __name__ == "__main__":
    sys.exit(main())
