"""The trainer page in a real browser: Debian's Chromium driven by Playwright, against the real server
(`python -m orchestrator trainer`) on freshly built FMUs.

Skipped only when /usr/bin/chromium is missing and CI is not set (under CI a missing browser fails).
Screenshots of each mode go to out/test-artifacts/ (docs/trainer/'s come from
`python -m orchestrator.trainer.screenshots`).
"""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = Path("/usr/bin/chromium")
# Without the background-networking flags Chromium keeps dialling out, which a closed network refuses.
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
ARTIFACTS = ROOT / "out" / "test-artifacts"
SERVER_START_S = 60
WAIT_MS = 60_000                # the longest wait on a condition (the whole 60 ft depth-change test: 3.4-3.6 s here)
MINUS = "\u2212"
MAX_SESSIONS = 2                # the server's limit here, so one test can fill it
CONSOLE = {"width": 1280, "height": 800}   # the screen the console is made for (docs/trainer.md)
PRINTED: dict[str, str] = {}    # what the server printed at start: the instructor's address

if not CHROMIUM.exists():
    if os.environ.get("CI"):
        pytest.fail(f"{CHROMIUM} is missing under CI (.ci/run installs Debian's chromium)", pytrace=False)
    pytest.skip(f"{CHROMIUM} is missing (apt-get install chromium; Playwright's own browsers are not used)",
                allow_module_level=True)
from playwright import sync_api  # noqa: E402  (the test extra; a missing package is an error, not a skip)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(fmu_dir, tmp_path_factory):
    """The real trainer server as a subprocess on the built FMUs; yields its base URL."""
    port = _free_port()
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    log_path = tmp_path_factory.mktemp("trainer") / "server.log"
    log = log_path.open("w")     # a file, not a pipe nobody reads, which would fill and stop the server
    process = subprocess.Popen(
        [sys.executable, "-m", "orchestrator", "trainer", "--host", "127.0.0.1", "--port", str(port),
         "--plant", str(fmu_dir / "SubmarinePlant.fmu"), "--controller", str(fmu_dir / "Controller8080.fmu"),
         "--max-sessions", str(MAX_SESSIONS), "--out", str(log_path.parent / "out")],
        cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT, text=True)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + SERVER_START_S
    while True:
        try:
            with urllib.request.urlopen(url + "/", timeout=2) as response:
                if response.status == 200:
                    break
        except OSError:
            pass
        if process.poll() is not None or time.monotonic() > deadline:
            process.kill()
            process.wait()
            log.close()
            pytest.fail(f"the trainer server did not come up on {url}:\n{log_path.read_text()}")
        time.sleep(0.1)     # the poll interval while it starts
    # the instructor's address, as the server printed it
    printed = log_path.read_text()
    while "instructor: " not in printed and time.monotonic() < deadline:
        time.sleep(0.1)
        printed = log_path.read_text()
    PRINTED["instructor"] = re.search(r"instructor: (\S+)", printed).group(1)
    yield url
    process.terminate()
    try:
        process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
    log.close()


@pytest.fixture(scope="module")
def browser():
    playwright = sync_api.sync_playwright().start()
    chromium = playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
    yield chromium
    chromium.close()
    playwright.stop()


class Page:
    """One page on the trainer, with what it logged and requested."""

    def __init__(self, browser, url, wait_for_session=True, viewport=CONSOLE):
        self.url = url
        self.context = browser.new_context(viewport=viewport, accept_downloads=True)
        self.page = self.context.new_page()
        self.console_errors: list[str] = []
        self.requests: list[str] = []
        self.failed: list[str] = []
        self.page.on("console", lambda m: m.type == "error" and self.console_errors.append(m.text))
        self.page.on("pageerror", lambda e: self.console_errors.append(str(e)))
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.on("requestfailed", lambda r: self.failed.append(r.url))
        self.page.on("response", lambda r: r.status >= 400 and self.failed.append(f"{r.status} {r.url}"))
        self.page.goto(url + "/")
        if wait_for_session:    # the first frame's status gives the simulated time
            self.wait_for("document.getElementById('time-readout').textContent.endsWith(' s')")

    def wait_for(self, expression: str, arg=None, timeout=WAIT_MS):
        self.page.wait_for_function(expression, arg=arg, timeout=timeout)

    def text(self, element_id: str) -> str:
        return self.page.text_content(f"#{element_id}")

    def number(self, element_id: str) -> float:
        """The first number in a readout (the page writes a real minus sign)."""
        match = re.search(r"[-+]?\d+(\.\d+)?", self.text(element_id).replace(MINUS, "-"))
        assert match, f"#{element_id} holds no number: {self.text(element_id)!r}"
        return float(match.group())

    def data(self, element_id: str, key: str) -> float:
        return float(self.page.get_attribute(f"#{element_id}", f"data-{key}"))

    def wait_readout(self, element_id: str, condition: str, timeout=WAIT_MS):
        """Wait until the readout's number x satisfies the JavaScript condition on x."""
        self.wait_for(f"""() => {{
            const m = document.getElementById({element_id!r}).textContent.replace('{MINUS}', '-')
                .match(/[-+]?\\d+(\\.\\d+)?/);
            if (!m) return false;
            const x = Number(m[0]);
            return {condition};
        }}""", timeout=timeout)

    def set_speed_factor_max(self):
        self.page.focus("#speed-factor")
        self.page.keyboard.press("End")     # a range input's End key: its maximum, as a user would
        self.page.locator("#speed-factor").blur()
        self.wait_readout("speed-factor-readout", "x === 50")

    def play(self):
        if self.text("running-readout") != "running":
            self.page.click("#play-button")
        self.wait_for("document.getElementById('running-readout').textContent === 'running'"
                      " && window.trainer.state.last !== null")

    def pause(self):
        if self.text("running-readout") != "paused":
            self.page.click("#play-button")
        self.wait_for("document.getElementById('running-readout').textContent === 'paused'")

    def tab(self, name: str):
        """Show one panel of the console's tabbed panel (trends, exercises, autopilot, weights, keys)."""
        self.page.click(f"#tab-{name}")
        self.wait_for(f"!document.getElementById('tab-{name}').getAttribute('aria-controls')"
                      f" || !document.getElementById(document.getElementById('tab-{name}')"
                      f".getAttribute('aria-controls')).hidden")

    def screenshot(self, name: str):
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        path = ARTIFACTS / f"trainer-{name}.png"
        self.page.screenshot(path=path, full_page=True)
        print(f"screenshot: {path}")

    def close(self):
        self.context.close()


@pytest.fixture
def trainer(browser, server):
    page = Page(browser, server)
    yield page
    page.close()


def test_page_loads_without_console_error_and_only_from_our_server(trainer):
    trainer.play()
    trainer.wait_for("window.trainer.state.history.length >= 3")
    assert trainer.console_errors == []
    assert trainer.failed == []
    origin = trainer.url.replace("http://", "")
    foreign = [u for u in trainer.requests if not re.match(rf"(http|ws)://{re.escape(origin)}/", u)]
    assert foreign == [], "the page must need nothing from the internet"
    for element_id in ("depth-readout", "pitch-readout", "stern-plane-readout", "bow-plane-readout",
                       "speed-readout", "time-readout", "cycles-readout", "busy-readout"):
        assert trainer.text(element_id) != "–", element_id
    assert trainer.text("depth-readout").endswith(" ft")
    assert trainer.text("speed-readout").endswith(" kn)")
    assert trainer.page.get_attribute("#csv-link", "href").endswith(".csv")
    unlabelled = trainer.page.evaluate("""[...document.querySelectorAll('input, select, button')]
        .filter(e => !(e.labels && e.labels.length) && !e.getAttribute('aria-label') && !e.textContent.trim())
        .map(e => e.outerHTML)""")
    assert unlabelled == [], "every control has a label"


def test_autopilot_depth_order_makes_the_boat_dive_on_the_page(trainer):
    assert trainer.text("mode-readout") == "autopilot"
    trainer.set_speed_factor_max()
    trainer.play()
    trainer.wait_for("window.trainer.state.history.length >= 2")
    target = trainer.number("ordered-depth-readout") + 60
    boat_y0 = trainer.data("side-view", "boat-y-px")
    px_per_ft = trainer.data("side-view", "px-per-ft")
    needle0 = trainer.data("depth-gauge", "needle-deg")
    trainer.page.fill("#ordered-depth", f"{target:.0f}")
    trainer.page.click("#orders-button")
    trainer.wait_readout("ordered-depth-readout", f"Math.abs(x - {target}) < 0.05")
    # the dashed order line moved at once to 60 ft further down
    assert trainer.data("side-view", "order-y-px") - boat_y0 == pytest.approx(60 * px_per_ft, abs=2)
    # the readout reaches the order: within 1 ft, and still there some 20 s (simulated) later
    trainer.wait_readout("depth-readout", f"Math.abs(x - {target}) < 1")
    t_reached = trainer.number("time-readout")
    trainer.wait_readout("time-readout", f"x > {t_reached + 20}")
    assert trainer.number("depth-readout") == pytest.approx(target, abs=1)
    # ... and the drawing dived with it: the hull ~60 ft lower, the gauge's needle turned on
    assert trainer.data("side-view", "boat-y-px") - boat_y0 == pytest.approx(60 * px_per_ft, abs=1.5 * px_per_ft)
    assert trainer.data("depth-gauge", "needle-deg") > needle0
    assert int(trainer.page.get_attribute("#trend-depth", "data-samples")) > 100
    # the 8080 panel: its last pass, as text
    assert re.fullmatch(r"\d{1,2},\d{3} T-states", trainer.text("cycles-readout"))
    assert re.fullmatch(r"\d\.\d\d % of the 0\.50 s sample period", trainer.text("busy-readout"))
    assert re.fullmatch(r"[0-9A-F]{4}H \([+−]?\d+ LSB\)", trainer.text("dac-stern-readout"))
    # IU = floor(u / 1.689 ft/s): trim speed 25.34 ft/s is 15.003 kn, and after the dive the speed hovers
    # within a few hundredths of the 15 kn boundary, so the 8080 takes row 15 or 14
    # (read at whatever simulated time the page is at then: 25.44-25.54 ft/s measured, the boat still a little
    # fast from the dive; 1 % of the trim speed is the bound)
    assert trainer.number("speed-readout") == pytest.approx(25.34, abs=0.26)
    assert trainer.text("table-index-readout") in ("14 (of 1..18)", "15 (of 1..18)")
    trainer.screenshot("autopilot")
    assert trainer.console_errors == []


def test_manual_keys_move_the_plane_indicators_and_the_boat_responds(trainer):
    trainer.page.keyboard.press("m")
    trainer.wait_for("document.getElementById('mode-readout').textContent === 'manual'")
    trainer.set_speed_factor_max()
    trainer.play()
    depth0 = trainer.number("depth-readout")
    stern_y0 = trainer.data("stern-plane-indicator", "actual-y-px")
    bow_y0 = trainer.data("bow-plane-indicator", "actual-y-px")
    stern0 = trainer.number("stern-order-readout")
    bow0 = trainer.number("bow-order-readout")
    for _ in range(10):
        trainer.page.keyboard.press("w")          # stern planes +1 deg each: bow down, the boat dives
    for _ in range(5):
        trainer.page.keyboard.press("ArrowDown")  # bow planes -1 deg each: dive too
    trainer.wait_readout("stern-order-readout", f"Math.abs(x - {stern0 + 10}) < 0.05")
    trainer.wait_readout("bow-order-readout", f"Math.abs(x - {bow0 - 5}) < 0.05")
    # the actuators follow at their rate limit and arrive within the dead zone
    trainer.wait_readout("stern-plane-readout", f"Math.abs(x - {stern0 + 10}) <= 0.55")
    trainer.wait_readout("bow-plane-readout", f"Math.abs(x - {bow0 - 5}) <= 0.55")
    assert trainer.data("stern-plane-indicator", "actual-y-px") < stern_y0   # + is up on the indicator
    assert trainer.data("bow-plane-indicator", "actual-y-px") > bow_y0
    # bow down and deeper: in the readouts, and in the drawing (its depth read back from the pixels,
    # which stays right when the view pages down)
    trainer.wait_readout("pitch-readout", "x < -0.5")
    trainer.wait_readout("depth-readout", f"x > {depth0 + 10}")
    trainer.pause()
    trainer.tab("keys")                       # the key table open in the screenshot
    drawn_depth = (trainer.data("side-view", "window-top-ft")
                   + trainer.data("side-view", "boat-y-px") / trainer.data("side-view", "px-per-ft"))
    assert drawn_depth == pytest.approx(trainer.number("depth-readout"), abs=0.1)
    assert drawn_depth > depth0 + 10
    assert trainer.data("side-view", "pitch-deg") == pytest.approx(trainer.number("pitch-readout"), abs=0.01)
    trainer.screenshot("manual")
    assert trainer.console_errors == []


def test_a_bad_websocket_message_is_refused_and_the_session_goes_on(trainer):
    session = trainer.page.evaluate("window.trainer.state.hello.session")
    trainer.set_speed_factor_max()
    trainer.play()
    trainer.page.evaluate("window.trainer.sendRaw('{this is not json')")
    trainer.wait_for("[...document.querySelectorAll('#notices .notice.error')]"
                     ".some(n => n.textContent.startsWith('Refused by the server'))")
    trainer.page.evaluate("window.trainer.send({type: 'orders', ordered_depth_ft: 'deep'})")
    trainer.wait_for("[...document.querySelectorAll('#notices .notice.error')]"
                     ".some(n => n.textContent.includes('ordered_depth_ft'))")
    notice = trainer.page.evaluate("[...document.querySelectorAll('#notices .notice.error')]"
                                   ".map(n => n.textContent).find(t => t.includes('ordered_depth_ft'))")
    assert notice == "Refused by the server: ordered_depth_ft: must be a number, got a string"
    # a huge integer as the speed factor and as the ordered depth: refused by range, the session kept
    for raw, field in ((f'{{"type": "speed", "factor": 1{"0" * 400}}}', "factor"),
                       (f'{{"type": "orders", "ordered_depth_ft": 1{"0" * 400}}}', "ordered_depth_ft")):
        trainer.page.evaluate("raw => window.trainer.sendRaw(raw)", raw)
        trainer.wait_for("f => [...document.querySelectorAll('#notices .notice.error')]"
                         ".some(n => n.textContent.startsWith(`Refused by the server: ${f}: a 401-digit integer`))",
                         arg=field)
    t = trainer.number("time-readout")
    trainer.wait_readout("time-readout", f"x > {t + 20}")
    assert trainer.page.evaluate("window.trainer.state.hello.session") == session
    assert trainer.text("connection").startswith("connected")
    assert trainer.number("ordered-depth-readout") == pytest.approx(100, abs=0.05)


def test_pause_single_step_and_reset(trainer):
    trainer.set_speed_factor_max()
    trainer.play()
    trainer.wait_readout("time-readout", "x >= 20")
    trainer.page.keyboard.press(" ")
    trainer.wait_for("document.getElementById('running-readout').textContent === 'paused'")
    period = trainer.page.evaluate("window.trainer.state.hello.sample_period_s")
    t = trainer.number("time-readout")
    trainer.page.click("#step-button")
    trainer.wait_readout("time-readout", f"x > {t}")
    assert trainer.number("time-readout") == pytest.approx(t + period, abs=1e-6)
    assert trainer.text("running-readout") == "paused"
    trainer.page.click("#reset-button")
    trainer.wait_readout("time-readout", "x === 0")


def test_an_exercise_shows_its_score_beside_the_autopilots(trainer):
    names = trainer.page.evaluate("window.trainer.state.hello.exercises.map(e => e.name)")
    assert len(names) >= 3
    trainer.set_speed_factor_max()
    trainer.tab("exercises")
    trainer.page.select_option("#exercise-select", names[0])
    trainer.page.click("#exercise-start")     # starts it running from its initial state
    trainer.wait_for("(e => e && e.done && e.score && e.autopilot_score)(window.trainer.state.status.exercise)")
    for prefix in ("score-", "autopilot-score-"):
        assert re.fullmatch(r"(\d+\.\d s|not settled)", trainer.text(prefix + "settle")), prefix
        assert re.fullmatch(r"\d+\.\d\d ft", trainer.text(prefix + "overshoot")), prefix
        assert re.fullmatch(r"\d+\.\d\d°/s", trainer.text(prefix + "activity")), prefix
        assert re.fullmatch(r"\d+\.\d points", trainer.text(prefix + "total")), prefix
    assert "done" in trainer.text("exercise-status")
    # flown in autopilot mode, the session is the autopilot's own run: the two columns agree
    assert trainer.text("mode-readout") == "autopilot"
    for row in ("settle", "overshoot", "activity", "total"):
        assert trainer.text(f"score-{row}") == trainer.text(f"autopilot-score-{row}"), row
    trainer.screenshot("exercise")


def test_the_session_downloads_as_the_csv_of_orchestrator_run(trainer):
    trainer.set_speed_factor_max()
    trainer.play()
    trainer.wait_readout("time-readout", "x >= 20")
    trainer.page.keyboard.press(" ")
    trainer.wait_for("document.getElementById('running-readout').textContent === 'paused'")
    trainer.tab("exercises")
    with trainer.page.expect_download() as download:
        trainer.page.click("#csv-link")
    rows = Path(download.value.path()).read_text().splitlines()
    header, units, last = rows[0].split(","), rows[1].split(","), rows[-1].split(",")
    assert header[0] == "time" and units[0] == "s"
    for column in ("plant.depth[ft]", "ordered_depth[ft]", "stern_plane[deg]", "controller.cycles"):
        assert column in header
    assert float(last[0]) == pytest.approx(trainer.number("time-readout"), abs=0.05)
    assert float(last[header.index("depth[ft]")]) == pytest.approx(trainer.number("depth-readout"), abs=0.05)


def test_orders_weights_and_the_error_limiter_are_set_while_running(trainer):
    trainer.set_speed_factor_max()
    trainer.play()
    trainer.page.fill("#ordered-pitch", "2")
    trainer.page.click("#orders-button")
    trainer.wait_readout("ordered-pitch-readout", "x === 2")
    trainer.tab("weights")
    for field, value in (("iw1", "2"), ("iw2", "4"), ("c1", "11.5"), ("c2", "8.5")):
        trainer.page.fill(f"#{field}", value)
    trainer.page.uncheck("#error-limiter")
    trainer.page.click("#weights-button")
    trainer.wait_for("(w => w.iw1 === 2 && w.iw2 === 4 && w.c1 === 11.5 && w.c2 === 8.5)"
                     "(window.trainer.state.status.weights)")
    trainer.wait_for("window.trainer.state.status.error_limiter === false")
    # the form now shows what the server holds, and the run goes on, with the order set before
    assert trainer.number("ordered-pitch-readout") == 2
    assert trainer.page.input_value("#c1") == "11.50"
    assert not trainer.page.is_checked("#error-limiter")
    trainer.play()
    t = trainer.number("time-readout")
    trainer.wait_readout("time-readout", f"x > {t + 5}")
    assert trainer.console_errors == []


def test_a_refused_connection_is_shown_and_the_page_reconnects(browser, server):
    pages = [Page(browser, server) for _ in range(MAX_SESSIONS)]
    extra = Page(browser, server, wait_for_session=False)     # there is no session left for it
    try:
        extra.wait_for("document.getElementById('connection').textContent.includes('code 1013')")
        assert "full" in extra.text("connection")
        pages.pop().close()                    # a session frees up: the page's next attempt gets it
        extra.wait_for("document.getElementById('connection').textContent.startsWith('connected')")
        extra.wait_for("document.getElementById('time-readout').textContent.endsWith(' s')")
    finally:
        extra.close()
        for page in pages:
            page.close()


def test_on_screen_controls_give_the_same_orders_as_the_keys(trainer):
    # 10x: at 50x on a loaded machine the dive below would reach collapse depth, which ends the run
    trainer.page.evaluate("window.trainer.send({type: 'speed', factor: 10})")
    trainer.wait_readout("speed-factor-readout", "x === 10")
    trainer.play()
    # in autopilot the planes refuse manual orders, with a notice, and the 8080 keeps them
    trainer.page.click('button[data-nudge="stern"][data-step="1"]')
    trainer.wait_for("[...document.querySelectorAll('#notices .notice')]"
                     ".some(n => n.textContent.includes('manual mode only'))")
    trainer.page.check("#mode-manual")
    trainer.wait_for("document.getElementById('mode-readout').textContent === 'manual'")
    stern0 = trainer.number("stern-order-readout")
    for _ in range(3):
        trainer.page.click('button[data-nudge="stern"][data-step="1"]')
    trainer.wait_readout("stern-order-readout", f"Math.abs(x - {stern0 + 3}) < 0.05")
    # the keys still work with the focus on the mode's radio button, and its arrows do not switch the mode
    bow0 = trainer.number("bow-order-readout")
    trainer.page.focus("#mode-manual")
    trainer.page.keyboard.press("ArrowDown")
    trainer.wait_readout("bow-order-readout", f"Math.abs(x - {bow0 - 1}) < 0.05")
    trainer.page.keyboard.press("w")
    trainer.wait_readout("stern-order-readout", f"Math.abs(x - {stern0 + 4}) < 0.05")
    assert trainer.page.is_checked("#mode-manual")
    trainer.page.focus("#rudder-order")
    for _ in range(4):
        trainer.page.keyboard.press("ArrowRight")     # the slider's own step: 0.5 deg
    trainer.wait_readout("rudder-order-readout", "Math.abs(x - 2) < 0.05")
    trainer.wait_readout("rudder-readout", "Math.abs(x - 2) <= 0.55")
    speed0 = trainer.number("command-speed-readout")
    trainer.page.click('button[data-nudge="speed"][data-step="-1"]')
    trainer.wait_readout("command-speed-readout", f"Math.abs(x - {speed0 - 1}) < 0.005")
    assert trainer.console_errors == []


# ---------------------------------------------------------------- the one-screen console
FLYING = ("side-view", "depth-gauge", "pitch-indicator", "heading-indicator", "speed-indicator",
          "stern-plane-indicator", "bow-plane-indicator", "rudder-indicator", "depth-readout", "pitch-readout",
          "heading-readout", "speed-readout", "stern-order-readout", "bow-order-readout", "rudder-order-readout",
          "plane-limit-readout", "ordered-depth", "ordered-pitch", "orders-button", "mode-autopilot",
          "mode-manual", "mode-readout", "play-button", "step-button", "reset-button", "speed-factor",
          "stern-order", "bow-order", "rudder-order", "speed-order", "mute-button", "time-readout")


def _outside_viewport(page, ids) -> list[str]:
    return page.evaluate("""ids => ids.filter(id => {
        const r = document.getElementById(id).getBoundingClientRect();
        return !(r.width > 0 && r.height > 0 && r.left >= 0 && r.top >= 0
                 && r.right <= innerWidth && r.bottom <= innerHeight);
    })""", list(ids))


@pytest.mark.parametrize("viewport", [CONSOLE, {"width": 1024, "height": 768}], ids=["1280x800", "1024x768"])
def test_everything_needed_to_fly_is_on_one_screen(browser, server, viewport):
    trainer = Page(browser, server, viewport=viewport)
    try:
        assert _outside_viewport(trainer.page, FLYING) == []
        assert trainer.page.evaluate("document.documentElement.scrollHeight <= innerHeight"
                                     " && document.documentElement.scrollWidth <= innerWidth")
        # the first action is said until the run starts
        assert trainer.page.is_visible("#start-prompt")
        assert "Press Play (Space) to start" in trainer.text("start-prompt")
        box = trainer.page.locator("#side-view").bounding_box()
        trainer.page.keyboard.press(" ")
        trainer.wait_for("document.getElementById('running-readout').textContent === 'running'")
        trainer.wait_for("document.getElementById('start-prompt').hidden")
        # clicking a plane button leaves the view where it is
        trainer.page.check("#mode-manual")
        trainer.wait_for("document.getElementById('mode-readout').textContent === 'manual'")
        for _ in range(3):
            trainer.page.click('button[data-nudge="bow"][data-step="1"]')
        trainer.wait_readout("bow-order-readout", "Math.abs(x - 3) < 0.05")
        assert trainer.page.evaluate("[scrollX, scrollY]") == [0, 0]
        assert trainer.page.locator("#side-view").bounding_box() == box
        assert _outside_viewport(trainer.page, FLYING) == []
        if viewport == CONSOLE:
            trainer.screenshot("console")
        # the 8080 tab with the gain computer's set shown fits as well, the right column without scrolling
        trainer.tab("autopilot")
        _computed_gains_posted(trainer)
        assert _outside_viewport(trainer.page, GAIN_PANEL) == []
        assert trainer.page.evaluate("(c => c.scrollHeight <= c.clientHeight)(document.getElementById('controls'))")
        assert trainer.console_errors == []
    finally:
        trainer.close()


GAIN_PANEL = ("gain-source-table", "gain-source-computed", "gain-source-readout", "gain-busy-readout",
              "gain-cycles-readout", "gain-posted-readout",
              *(f"gain-{plane}-{i}" for plane in ("stern", "bow") for i in range(1, 5)))


def _step_until(trainer, condition: str, most: int = 40) -> None:
    """Single steps (the Step button) until the JavaScript condition on the latest sample `s` holds."""
    for steps in range(most + 1):
        if trainer.page.evaluate(f"(s => Boolean(s && ({condition})))(window.trainer.state.last)"):
            return
        if steps == most:
            break
        t = trainer.page.evaluate("window.trainer.state.status.t_s")
        trainer.page.click("#step-button")
        trainer.wait_for(f"window.trainer.state.last && window.trainer.state.last.t_s > {t}")
    raise AssertionError(f"not after {most} steps: {condition}")


def _computed_gains_posted(trainer) -> dict:
    """The computed switch thrown, stepped until the first set is posted: that sample. Before it the panel
    says the planes get zero orders (the computed-gains ROM has no table)."""
    trainer.page.check("#gain-source-computed")
    trainer.wait_for("window.trainer.state.status.gain_source === 'computed' && !window.trainer.state.status.running"
                     " && window.trainer.state.status.t_s === 0")
    _step_until(trainer, "s.t_s > 0", most=1)
    assert trainer.page.evaluate("window.trainer.state.last.gain_solutions") == 0
    trainer.wait_for("document.getElementById('gain-source-readout').textContent.startsWith('computed')")
    assert trainer.text("gain-source-readout") == "computed: zero plane orders (no gains) until the first set"
    assert trainer.text("gain-table-note") == "No set posted yet: the depth and pitch law gives the planes zero orders."
    _step_until(trainer, "s.gain_solutions >= 1")
    return trainer.page.evaluate("window.trainer.state.last")


def _shown_gains(trainer) -> dict:
    return {plane: [float(trainer.text(f"gain-{plane}-{i}").replace(",", "").replace(MINUS, "-"))
                    for i in range(1, 5)] for plane in ("stern", "bow")}


def test_the_8080_panel_shows_the_gain_computer_solving_and_its_new_set(trainer):
    """Table mode says the row; switched to computed the panel shows the second 8080 busy from t = 0, then
    its set (the numbers the server sent), T-states and seconds at 2 MHz; a weight change makes it busy while
    the table keeps the old set, and the new set arrives some samples later, its changed gains marked."""
    trainer.tab("autopilot")
    trainer.wait_for("document.getElementById('gain-source-readout').textContent !== '–'")
    assert trainer.text("gain-source-readout") == "table, its row chosen at the first pass"   # t = 0
    _step_until(trainer, "s.t_s > 0", most=1)
    assert trainer.text("gain-source-readout") == "table, 15 kn row, iw1 3, iw2 3, ÷ c 10.0 / 10.0"
    assert trainer.text("gain-busy-readout") == "not used (table)" and trainer.text("gain-stern-1") == "–"
    assert trainer.page.is_checked("#gain-source-table")
    first = _computed_gains_posted(trainer)
    assert trainer.page.is_checked("#gain-source-computed")
    assert trainer.text("gain-source-readout") == "computed: the newest of 1 set posted"
    assert _shown_gains(trainer) == first["gains"]
    cycles = first["gain_solution_cycles"]
    assert trainer.text("gain-cycles-readout") == f"{cycles:,} T-states = {cycles / 2e6:.3f} s at 2 MHz"
    ago = first["t_s"] - first["gain_posted_s"]
    assert trainer.text("gain-posted-readout") == f"at {first['gain_posted_s']:.2f} s, {ago:.1f} s ago"
    trainer.tab("weights")
    trainer.page.fill("#iw1", "5")
    trainer.page.click("#weights-button")
    trainer.wait_for("window.trainer.state.status.weights.iw1 === 5")
    trainer.tab("autopilot")
    changed_at = trainer.page.evaluate("window.trainer.state.status.t_s")
    _step_until(trainer, "s.gain_computer_busy", most=1)
    assert trainer.text("gain-busy-readout").startswith(f"solving since {changed_at:.1f} s")
    assert _shown_gains(trainer) == first["gains"]                 # the old set flies meanwhile
    _step_until(trainer, "s.gain_solutions >= 2")
    new = trainer.page.evaluate("window.trainer.state.last")
    assert trainer.text("gain-source-readout") == "computed: the newest of 2 sets posted"
    assert new["t_s"] - changed_at > 2 * 0.5                       # more than one sample period later
    assert _shown_gains(trainer) == new["gains"] != first["gains"]
    marked = trainer.page.evaluate("[...document.querySelectorAll('#gain-table td.changed')].map(e => e.id)")
    assert marked == [f"gain-{p}-{i}" for p in ("stern", "bow") for i in range(1, 5)
                      if new["gains"][p][i - 1] != first["gains"][p][i - 1]] != []
    trainer.screenshot("gain-computer")
    assert trainer.console_errors == []


def test_stacked_notices_leave_the_time_controls_free(trainer):
    for i in range(6):
        trainer.page.evaluate("i => window.trainer.send({type: 'speed', factor: 100 + i})", i)
    trainer.wait_for("document.querySelectorAll('#notices .notice').length >= 4")
    covered = trainer.page.evaluate("""() => {
        const box = (e) => e.getBoundingClientRect();
        const meets = (a, b) => a.left < b.right && b.left < a.right && a.top < b.bottom && b.top < a.bottom;
        const guarded = ['time-controls', 'controls', 'side-view', 'instruments'].map(id => box(document.getElementById(id)));
        return [...document.querySelectorAll('#notices .notice')].filter(n => guarded.some(g => meets(box(n), g))).length;
    }""")
    assert covered == 0
    for control in ("play-button", "step-button", "reset-button", "speed-factor"):   # nothing on top of them
        assert trainer.page.evaluate("""id => { const r = document.getElementById(id).getBoundingClientRect();
            return document.elementFromPoint(r.left + r.width / 2, r.top + r.height / 2).id === id; }""", control)


def test_a_dive_sounds_its_alarms_mutes_and_ends_at_collapse_depth(trainer):
    limits = trainer.page.evaluate("window.trainer.state.hello.limits")
    assert (limits["test_depth_ft"], limits["collapse_depth_ft"]) == (1300, 1950)   # hypothetical-sub.toml
    assert trainer.text("depth-limits-readout") == "1300 ft / 1950 ft"
    trainer.page.keyboard.press("m")
    trainer.wait_for("document.getElementById('mode-readout').textContent === 'manual'")
    trainer.set_speed_factor_max()
    trainer.page.focus("#stern-order")
    trainer.page.keyboard.press("End")       # full dive: +36 deg, a key press (which lets the page sound)
    trainer.page.locator("#stern-order").blur()
    trainer.play()
    chip = "n => !!document.querySelector(`#alarms li[data-alarm='${n}']`)"
    trainer.wait_for(chip, arg="stern-plane-limit")
    trainer.wait_for(chip, arg="pitch-30")        # pitch-20 before it, maybe within one frame: sounded
    sounded = trainer.page.evaluate("window.trainer.alarms.sounded")
    assert {"stern-plane-limit", "pitch-20", "pitch-30"} <= set(sounded)
    trainer.page.click("#mute-button")                     # muted: shown, not sounded
    assert trainer.page.get_attribute("#mute-button", "aria-pressed") == "true"
    before = len(trainer.page.evaluate("window.trainer.alarms.sounded"))
    # the boat plunges (pitch near -80 deg): test depth to collapse may pass within a frame or two
    seen = "n => window.trainer.alarms.seen.includes(n)"
    trainer.wait_for(seen, arg="collapse")
    assert trainer.page.evaluate(seen, "test-depth")
    assert trainer.page.is_visible("#alarms li[data-alarm='collapse']")
    # the 8080 still computes in manual mode; far below its order its D/A asks for more than the limit
    assert "saturated command" in trainer.text("controller-bow-readout")
    assert "saturated" in trainer.page.get_attribute("#controller-bow-readout", "class")
    trainer.wait_for("document.getElementById('running-readout').textContent === 'paused'")
    assert trainer.page.is_visible("#lost-banner")
    assert "below collapse depth" in trainer.text("lost-banner")
    assert trainer.number("depth-readout") > 1950
    assert len(trainer.page.evaluate("window.trainer.alarms.sounded")) == before
    trainer.screenshot("collapse")
    trainer.page.click("#play-button")                     # the run stays stopped
    t = trainer.number("time-readout")
    trainer.page.wait_for_timeout(500)
    assert trainer.number("time-readout") == t and trainer.text("running-readout") == "paused"
    trainer.page.click("#reset-button")
    trainer.wait_for("document.getElementById('lost-banner').hidden")
    trainer.wait_for("document.querySelectorAll('#alarms li').length === 0")
    assert trainer.console_errors == []


# ---------------------------------------------------------------- the instructor
def test_the_instructors_casualty_reaches_the_trainees_tab_and_the_instructor_ends_it(browser, server, trainer):
    context = browser.new_context(viewport=CONSOLE)
    desk = context.new_page()
    try:
        assert desk.goto(server + "/instructor").status == 403
        assert desk.goto(server + "/instructor?token=wrong").status == 403
        assert desk.goto(PRINTED["instructor"]).status == 200
        session = trainer.page.evaluate("window.trainer.state.hello.session")
        desk.wait_for_function("s => document.querySelector(`#session-table tr[data-session='${s}']`)", arg=session)
        desk.click(f"#session-table tr[data-session='{session}'] .watch-button")
        desk.wait_for_function("s => window.instructor.state.watched === s", arg=session)
        desk.wait_for_function("!document.getElementById('watched').hidden")
        row = f"#session-table tr[data-session='{session}'] td"
        assert desk.locator(row).nth(2).text_content() == "autopilot, table gains"   # mode and gain source
        offered = desk.evaluate("[...document.getElementById('casualty-input').options].map(o => o.value)")
        # what this plant FMU's inputs allow (the controller feeds the rudder: its heading autopilot)
        assert offered == ["command_speed", "stern_plane_jammed", "bow_plane_jammed", "rudder_jammed",
                           "flooding_rate", "main_ballast_blow"]
        trainer.set_speed_factor_max()
        trainer.play()
        # a jammed rudder: set at 20 s, when the trainee has it at 20 deg; it stays there after an order to 0
        trainer.page.keyboard.press("m")
        for _ in range(20):
            trainer.page.keyboard.press("a")
        desk.select_option("#casualty-input", "rudder_jammed")
        desk.check("#casualty-flag")
        desk.fill("#casualty-at", "20")
        desk.click("#inject-button")
        trainer.wait_readout("rudder-readout", "Math.abs(x + 20) <= 0.55")
        trainer.wait_readout("time-readout", "x > 21")
        for _ in range(20):
            trainer.page.keyboard.press("d")
        trainer.wait_readout("rudder-order-readout", "x === 0")
        trainer.wait_readout("time-readout", "x > 30")
        assert abs(trainer.number("rudder-readout") + 20) <= 0.55
        desk.wait_for_function("[...document.querySelectorAll('#session-table td')]"
                               ".some(td => td.textContent.startsWith('rudder_jammed = true'))")
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        desk.screenshot(path=ARTIFACTS / "trainer-instructor.png")
        desk.click("#end-button")
        trainer.wait_for("document.getElementById('connection').textContent.includes('code 4003')")
        assert "ended by the instructor" in trainer.text("connection")
    finally:
        context.close()


def test_the_heading_autopilot_and_the_trim_loop_are_switched_and_shown(trainer):
    """Key H switches the heading autopilot, a heading order turns the boat there on the page; key T
    switches the trim loop; the tab shows the ordered heading, the tanks and the pump orders."""
    trainer.page.click("#tab-heading-trim")
    trainer.set_speed_factor_max()
    trainer.play()
    trainer.wait_for("window.trainer.state.history.length >= 2")
    assert trainer.text("trim-forward-readout") == "35.0 t" and trainer.text("trim-auxiliary-readout") == "70.0 t"
    assert trainer.text("trim-pump-readout") == "0 %"
    trainer.page.fill("#heading-order", "-30")
    trainer.page.click("#heading-order-button")
    trainer.wait_for("window.trainer.state.last.ordered_heading_deg === -30")
    assert trainer.text("heading-ordered-readout") == "330.0°"      # a compass heading
    trainer.page.locator("body").press("h")
    trainer.wait_for("window.trainer.state.last.heading_autopilot === true")
    assert trainer.page.is_checked("#heading-autopilot")
    trainer.wait_for("Math.abs(window.trainer.state.last.heading_deg + 30) < 1")
    trainer.page.locator("body").press("t")
    trainer.wait_for("window.trainer.state.last.trim_control === true")
    assert trainer.page.is_checked("#trim-control")
    trainer.page.locator("body").press("h")
    trainer.wait_for("window.trainer.state.last.heading_autopilot === false")
    trainer.screenshot("heading-trim")
    assert trainer.console_errors == []


# ---------------------------------------------------------------- casualty drills
def test_a_jam_dive_drill_flown_from_the_keyboard_to_its_score(trainer):
    trainer.set_speed_factor_max()
    trainer.tab("exercises")
    trainer.page.select_option("#exercise-select", "drill-jam-dive")
    assert "stern planes jammed at full dive" in trainer.text("exercise-description")
    trainer.page.click("#exercise-start")
    trainer.page.locator("#exercise-start").blur()
    trainer.page.keyboard.press("m")
    trainer.wait_for("document.getElementById('mode-readout').textContent === 'manual'")
    # the casualty: the stern planes driven to full dive, then jammed there
    trainer.wait_for("document.getElementById('casualty-readout').textContent.includes('jammed at full dive')"
                     " && document.getElementById('casualty-readout').textContent.includes('since')")
    assert trainer.page.is_visible("#casualty-readout")
    # the recovery, keyed in paused (at 50x the keys would come too late): bow planes to full rise, all
    # stop, emergency blow; then on
    trainer.page.keyboard.press(" ")
    trainer.wait_for("document.getElementById('running-readout').textContent === 'paused'")
    for _ in range(40):
        trainer.page.keyboard.press("ArrowUp")
    trainer.page.keyboard.press("x")
    trainer.page.keyboard.press("b")
    trainer.wait_for("document.getElementById('drill-blow-button').getAttribute('aria-pressed') === 'true'")
    trainer.wait_for("document.getElementById('speed-order-value').textContent === '0.0 ft/s'")
    trainer.page.keyboard.press(" ")
    trainer.wait_readout("command-speed-readout", "x === 0")
    trainer.wait_readout("bow-order-readout", "x === 36")
    assert trainer.number("stern-plane-readout") == 35.5      # held at the jam
    trainer.wait_for("(e => e && e.done && e.score && e.autopilot_score)(window.trainer.state.status.exercise)")
    assert not trainer.page.is_hidden("#drill-score-rows")
    mine, autopilot = trainer.number("drill-score-deepest"), trainer.number("drill-autopilot-deepest")
    # blown in time she comes up; the 8080 with its stern planes jammed goes on down to collapse depth
    assert mine < 1950 and autopilot > 1950
    assert trainer.text("drill-autopilot-reached") == "collapse depth: boat lost"
    assert trainer.text("drill-score-reached") in ("neither", "surface (sail out)")
    assert re.fullmatch(r"\d+\.\d points", trainer.text("score-total"))
    assert trainer.text("autopilot-score-total") == "none: boat lost"
    trainer.screenshot("drill")
    assert trainer.console_errors == []


def test_an_instructors_flooding_reaches_the_trainees_instruments(browser, server, trainer):
    context = browser.new_context(viewport=CONSOLE)
    desk = context.new_page()
    try:
        desk.goto(PRINTED["instructor"])
        session = trainer.page.evaluate("window.trainer.state.hello.session")
        desk.wait_for_function("s => document.querySelector(`#session-table tr[data-session='${s}']`)", arg=session)
        desk.click(f"#session-table tr[data-session='{session}'] .watch-button")
        desk.wait_for_function("s => window.instructor.state.watched === s", arg=session)
        names = desk.evaluate("[...document.getElementById('casualty-name').options].map(o => o.value)")
        assert names == ["jam-dive", "jam-rise", "bow-jam", "loss-of-propulsion", "flooding", "blow"]
        desk.select_option("#casualty-name", "flooding")
        desk.fill("#casualty-rate", "20000")
        desk.fill("#casualty-name-at", "5")
        desk.click("#casualty-name-button")
        trainer.set_speed_factor_max()
        trainer.page.keyboard.press("m")        # nobody at the planes: the water has its way
        trainer.play()
        trainer.wait_for("document.getElementById('casualty-readout').textContent.includes('flooding 20000 kg/s')")
        assert trainer.number("time-readout") >= 5
        # the engine room is aft: she goes bow up, on the pitch readout and indicator
        trainer.wait_readout("pitch-readout", "x > 5")
        desk.wait_for_function("[...document.querySelectorAll('#session-table td')]"
                               ".some(td => td.textContent.includes('flooding (held)'))")
        assert trainer.console_errors == []
    finally:
        context.close()
