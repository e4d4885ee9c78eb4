// The alarms the server raises (orchestrator/trainer/alarms.py): one chip each in the header, and a tone
// through Web Audio when one comes on (two short high tones for danger, one lower for a warning). The
// server decides what is on; the page only shows and sounds it.

const TONE = { danger: [[880, 0], [880, 0.25]], warning: [[660, 0]] };   // [Hz, start s]
const TONE_S = 0.18;

export class Alarms {
  constructor(list, muteButton) {
    this.list = list;
    this.muteButton = muteButton;
    this.definitions = {};      // name -> {text, level}
    this.active = new Set();
    this.muted = false;
    this.audio = null;          // made on the first user gesture (a browser's autoplay rule)
    this.sounded = [];          // the alarms a tone was started for, in order (for the tests)
    this.seen = [];             // every alarm that came on, sounded or not, in order
    muteButton.addEventListener("click", () => this.setMuted(!this.muted));
    const unlock = () => {
      if (!this.audio && window.AudioContext) this.audio = new AudioContext();
      if (this.audio && this.audio.state === "suspended") this.audio.resume();
    };
    document.addEventListener("keydown", unlock, { capture: true });
    document.addEventListener("pointerdown", unlock, { capture: true });
  }

  configure(definitions) {
    this.definitions = Object.fromEntries((definitions || []).map((d) => [d.name, d]));
    this.active = new Set();
    this.list.replaceChildren();
  }

  setMuted(muted) {
    this.muted = muted;
    this.muteButton.setAttribute("aria-pressed", String(muted));
    this.muteButton.textContent = muted ? "Sound off" : "Sound on";
  }

  // A frame's samples in order: each alarm that comes on in any of them sounds (a frame at 50x holds a
  // few seconds of simulated time, and an alarm may come and go within it); the last one is shown.
  show(samples) {
    let before = this.active;
    for (const sample of samples) {
      const on = new Set(sample.alarms || []);
      for (const name of on) {
        if (!before.has(name)) { this.seen.push(name); this.sound(name); }
      }
      before = on;
    }
    const now = before;
    const same = now.size === this.active.size && [...now].every((n) => this.active.has(n));
    if (same) return;
    this.active = now;
    this.list.replaceChildren(...[...now].map((name) => {
      const d = this.definitions[name] || { text: name, level: "danger" };
      const item = document.createElement("li");
      item.className = d.level;
      item.dataset.alarm = name;
      item.textContent = d.text;
      return item;
    }));
  }

  sound(name) {
    if (this.muted || !this.audio) return;
    const level = (this.definitions[name] || {}).level === "warning" ? "warning" : "danger";
    const t0 = this.audio.currentTime;
    for (const [hz, start] of TONE[level]) {
      const osc = this.audio.createOscillator();
      const gain = this.audio.createGain();
      osc.frequency.value = hz;
      gain.gain.value = 0.15;
      osc.connect(gain).connect(this.audio.destination);
      osc.start(t0 + start);
      osc.stop(t0 + start + TONE_S);
    }
    this.sounded.push(name);
  }
}
