// reflet serve: the page's entry. One WebSocket carries operations (JSON), the session's state (JSON)
// and images (binary frames of linear radiance, see view.js); the editor, the render view and the BRDF
// panel are built from the state and the scene schema.

import { RenderView, parseFrame, VIEW } from "./view.js";
import { Editor } from "./editor.js";
import { Lab } from "./lab.js";

const $ = (id) => document.getElementById(id);

class App {
  constructor() {
    this.nextId = 1;
    this.waiting = new Map(); // id → { resolve, sent, op }
    this.state = null;
    this.schema = null;
    // Measurements for the tests and the latency benchmark.
    this.stats = { latencies: [], painted: [], frames: 0, errors: [] };
    this.view = new RenderView($("view"), $("stage"), $("split"), {
      orbit: (position, gesture) => this.edit("camera.position", position, gesture),
      painted: (frame, time) => this.painted(frame, time),
    });
    this.view.camera = () => this.state?.desc.camera;
    this.editor = new Editor(this);
    this.lab = new Lab(this);
    this.bindControls();
    this.connect();
  }

  connect() {
    const url = new URL("ws", location.href);
    url.protocol = location.protocol === "https:" ? "wss:" : "ws:";
    this.socket = new WebSocket(url);
    this.socket.binaryType = "arraybuffer";
    this.socket.onopen = () => this.status("connected");
    this.socket.onclose = () => {
      this.status("disconnected: is `reflet serve` still running? Reload to reconnect.");
      for (const w of this.waiting.values()) w.resolve({ type: "error", message: "disconnected" });
      this.waiting.clear();
    };
    this.socket.onmessage = (e) => {
      if (typeof e.data === "string") this.receive(JSON.parse(e.data));
      else this.frame(parseFrame(e.data));
    };
  }

  /// Sends an operation; resolves with its reply.
  send(op) {
    const id = this.nextId++;
    const message = { ...op, id };
    return new Promise((resolve) => {
      this.waiting.set(id, { resolve, sent: performance.now(), op: op.op });
      if (this.socket.readyState !== WebSocket.OPEN) {
        this.waiting.delete(id);
        resolve({ type: "error", message: "not connected" });
        return;
      }
      this.socket.send(JSON.stringify(message));
    });
  }

  /// Sets the value at `key`; an error comes back as the scene file's own message.
  async edit(key, value, gesture) {
    const sent = performance.now();
    const reply = await this.send({ op: "edit", key, value, gesture: gesture ?? null });
    if (reply.type === "ok") this.measure(sent, reply.version);
    return reply;
  }

  receive(m) {
    if (m.type === "hello") {
      this.schema = m.schema;
      return;
    }
    if (m.type === "state") {
      this.setState(m);
      return;
    }
    const w = m.id != null ? this.waiting.get(m.id) : null;
    if (w) {
      this.waiting.delete(m.id);
      w.resolve(m);
    }
    if (m.type === "error") {
      this.stats.errors.push(m.message);
      if (!w || (w.op !== "edit" && w.op !== "lab")) this.showMessage(m.message);
    }
  }

  setState(s) {
    s.desc = shortest(s.desc);
    if (s.pinned) s.pinned.desc = shortest(s.pinned.desc);
    const first = this.state == null;
    const previous = this.state;
    this.state = s;
    $("file").textContent = s.file ?? `${s.name} (built in: Save as to keep it)`;
    $("dirty").hidden = !s.dirty;
    $("undo").disabled = !s.can_undo;
    $("redo").disabled = !s.can_redo;
    if (first) $("linear").checked = s.desc.render.display === "linear";
    this.view.setPinned(s.pinned);
    this.editor.update(s, previous);
    this.lab.update(s, previous);
    this.updateDownloads();
  }

  frame(f) {
    if (!f) return;
    if (f.view === VIEW.sphere || f.view === VIEW.pinnedSphere) {
      this.lab.sphere(f);
      return;
    }
    this.stats.frames++;
    this.view.show(f);
    const total = f.total || f.spp;
    $("spp").textContent = `${f.spp}/${total} spp${f.done ? " ✓" : ""}`;
  }

  /// A main frame reached the screen: the latencies of edits it answers are known.
  painted(frame, time) {
    if (frame.view !== VIEW.main) return;
    this.stats.painted.push({ version: frame.version, spp: frame.spp, time });
    if (this.stats.painted.length > 2000) this.stats.painted.splice(0, 1000);
    this.resolveLatencies();
  }

  measure(sent, version) {
    this.pendingLatency = this.pendingLatency ?? [];
    this.pendingLatency.push({ sent, version });
    this.resolveLatencies();
  }

  resolveLatencies() {
    if (!this.pendingLatency) return;
    this.pendingLatency = this.pendingLatency.filter((p) => {
      const first = this.stats.painted.find((q) => q.version >= (p.version >>> 0) && q.time >= p.sent);
      if (!first) return true;
      this.stats.latencies.push(first.time - p.sent);
      return false;
    });
  }

  status(text) {
    $("status").textContent = text;
  }

  showMessage(text) {
    const m = $("message");
    m.textContent = text;
    m.hidden = !text;
    clearTimeout(this.messageTimer);
    if (text) this.messageTimer = setTimeout(() => (m.hidden = true), 12000);
  }

  exposure() {
    return Number($("exposure").value);
  }

  linear() {
    return $("linear").checked;
  }

  updateDownloads() {
    const q = `exposure=${this.exposure()}&display=${this.linear() ? "linear" : "srgb"}`;
    $("png").href = `api/image.png?${q}`;
    $("exr").href = `api/image.exr?exposure=${this.exposure()}`;
  }

  async history(op) {
    const r = await this.send({ op });
    if (r.type === "error") this.showMessage(r.message);
  }

  async save() {
    const r = await this.send({ op: "save" });
    if (r.type === "ok") this.showMessage(`saved ${r.file}`);
    else if (this.state && !this.state.file) await this.saveAs();
  }

  async saveAs() {
    const suggested = this.state?.file ?? "scene.toml";
    const file = prompt("Save as (a .toml or .json file in the scene's folder):", suggested);
    if (!file) return;
    let r = await this.send({ op: "save_as", file });
    if (r.type === "error" && /exists/.test(r.message) && confirm(`${file} exists. Replace it?`)) {
      r = await this.send({ op: "save_as", file, overwrite: true });
    }
    this.showMessage(r.type === "ok" ? `saved ${r.file}` : r.message);
  }

  bindControls() {
    $("undo").onclick = () => this.history("undo");
    $("redo").onclick = () => this.history("redo");
    $("save").onclick = () => this.save();
    $("save-as").onclick = () => this.saveAs();
    const redraw = () => {
      $("exposure-value").textContent = this.exposure().toFixed(1);
      this.view.setDisplay(this.exposure(), this.linear());
      this.lab.setDisplay(this.exposure(), this.linear());
      this.updateDownloads();
    };
    $("exposure").oninput = redraw;
    $("linear").onchange = redraw;
    document.addEventListener("keydown", (e) => {
      if (!(e.ctrlKey || e.metaKey) || e.target.matches("input[type=text], input[type=number]")) return;
      const k = e.key.toLowerCase();
      if (k === "z" && !e.shiftKey) this.history("undo");
      else if ((k === "z" && e.shiftKey) || k === "y") this.history("redo");
      else if (k === "s") this.save();
      else return;
      e.preventDefault();
    });
    redraw();
  }
}

/// The description's numbers are f32 widened to f64 (0.3 arrives as 0.30000001192092896): each becomes
/// the shortest decimal that is the same f32.
function shortest(v) {
  if (typeof v === "number") {
    if (Number.isInteger(v)) return v;
    const f = Math.fround(v);
    for (let p = 1; p <= 9; p++) {
      const d = Number(v.toPrecision(p));
      if (Math.fround(d) === f) return d;
    }
    return v;
  }
  if (Array.isArray(v)) return v.map(shortest);
  if (v && typeof v === "object") return Object.fromEntries(Object.entries(v).map(([k, x]) => [k, shortest(x)]));
  return v;
}

window.reflet = new App();
