// The BRDF panel of the selected material, updated on every change: the polar lobe (linear or log, f·cos
// θo or f), the hemisphere lobe, the albedo curve with its furnace twin, the lit sphere, and the
// validation battery on demand. With a pinned material (compare mode) its curves are drawn beside.

import { polar, lobe3d, albedoPlot, luminance, COLOURS } from "./plots.js";
import { develop, VIEW } from "./view.js";

const $ = (id) => document.getElementById(id);

export class Lab {
  constructor(app) {
    this.app = app;
    this.material = null;
    this.data = null;
    this.spheres = {};
    this.yaw = -0.6;
    this.pitch = 0.35;
    this.exposure = 0;
    this.linear = false;
    this.requested = 0;
    this.lastDesc = null;
    $("theta-i").oninput = () => {
      $("theta-i-value").textContent = `${$("theta-i").value}°`;
      this.request();
    };
    $("log").onchange = () => this.draw();
    $("fcos").onchange = () => this.draw();
    $("pin").onclick = () => this.togglePin();
    $("check").onclick = () => this.check();
    this.bindTurn($("lobe3d"));
  }

  select(name) {
    if (name === this.material) return;
    this.material = name;
    $("lab-material").textContent = name;
    $("check-table").hidden = true;
    $("check-summary").textContent = "";
    this.request();
  }

  /// The state changed: ask again if the material (or the pinned one) did.
  update(state, previous) {
    const desc = JSON.stringify([state.desc.materials[this.material], state.pinned]);
    const pinned = state.pinned?.material === this.material;
    $("pin").textContent = state.pinned ? `Unpin ${state.pinned.material}` : "Pin for compare";
    $("sphere-pinned").hidden = !pinned;
    if (desc !== this.lastDesc) {
      this.lastDesc = desc;
      this.request();
    }
  }

  setDisplay(exposure, linear) {
    this.exposure = exposure;
    this.linear = linear;
    for (const f of Object.values(this.spheres)) this.drawSphere(f);
  }

  async request() {
    if (!this.material || !this.app.state) return;
    const n = ++this.requested;
    const reply = await this.app.send({
      op: "lab",
      material: this.material,
      theta_i: Number($("theta-i").value),
      samples: 4096,
      sphere_size: 160,
    });
    if (n !== this.requested && reply.type !== "error") return;
    if (reply.type === "error") {
      if (n === this.requested) {
        $("lab-note").textContent = reply.message;
        this.data = null;
        this.draw();
      }
      return;
    }
    this.data = reply;
    $("lab-note").textContent = `${reply.current.model}, energy ${reply.current.energy}${reply.current.delta ? " (a delta lobe: nothing to plot but the sphere)" : ""}`;
    this.draw();
    this.app.stats.lab = (this.app.stats.lab ?? 0) + 1;
  }

  sphere(frame) {
    this.spheres[frame.view] = frame;
    this.drawSphere(frame);
  }

  drawSphere(frame) {
    const canvas = frame.view === VIEW.pinnedSphere ? $("sphere-pinned") : $("sphere");
    canvas.width = frame.width;
    canvas.height = frame.height;
    const img = new ImageData(frame.width, frame.height);
    develop(frame, img, this.exposure, this.linear);
    canvas.getContext("2d").putImageData(img, 0, 0);
  }

  /// Every series of the panel: the current material's, then the pinned one's.
  series() {
    const d = this.data;
    if (!d) return [];
    const out = [{ n: d.current, label: this.material, colour: COLOURS[0] }];
    if (d.pinned) out.push({ n: d.pinned, label: `${this.material} (pinned)`, colour: COLOURS[1] });
    return out;
  }

  draw() {
    const fcos = $("fcos").checked;
    const thetaI = this.data?.theta_i ?? Number($("theta-i").value);
    const series = this.series();
    const curves = series.map((s) => {
      const t = s.n.lobe.theta_o;
      const values = s.n.lobe.f.map((f, i) => luminance(f) * (fcos ? Math.max(0, Math.cos((t[i] * Math.PI) / 180)) : 1));
      return { theta_o: t, values, colour: s.colour, label: s.label };
    });
    const result = polar($("polar"), curves, thetaI, { log: $("log").checked, quantity: fcos ? "f·cos θo" : "f" });
    this.app.stats.peak = result.peak;
    if (series.length) {
      const h = series[0].n.hemisphere;
      lobe3d($("lobe3d"), series.map((s) => ({ values: s.n.hemisphere.f_cos.map(luminance), colour: s.colour })), h.n_theta, h.n_phi, thetaI, this.yaw, this.pitch);
      const curvesOf = (s) => {
        const a = s.n.albedo;
        const one = (list, dashed, what) => ({
          theta_o: a.theta_o,
          mean: list.map((e) => luminance(e.mean)),
          err: list.map((e) => luminance(e.std_error)),
          colour: s.colour,
          dashed,
          label: `${s.label} ${what}`,
        });
        return [one(a.albedo, false, "albedo"), one(a.furnace, true, `furnace (${s.n.energy})`)];
      };
      albedoPlot($("albedo"), series.flatMap(curvesOf));
    } else {
      lobe3d($("lobe3d"), [], 1, 1, thetaI, this.yaw, this.pitch);
      albedoPlot($("albedo"), []);
    }
  }

  bindTurn(canvas) {
    let drag = null;
    canvas.addEventListener("pointerdown", (e) => {
      canvas.setPointerCapture(e.pointerId);
      drag = { x: e.clientX, y: e.clientY, yaw: this.yaw, pitch: this.pitch };
    });
    canvas.addEventListener("pointermove", (e) => {
      if (!drag) return;
      this.yaw = drag.yaw + (e.clientX - drag.x) * 0.01;
      this.pitch = Math.max(-0.2, Math.min(1.5, drag.pitch + (e.clientY - drag.y) * 0.01));
      this.draw();
    });
    canvas.addEventListener("pointerup", () => (drag = null));
  }

  async togglePin() {
    const state = this.app.state;
    const r = state?.pinned ? await this.app.send({ op: "unpin" }) : await this.app.send({ op: "pin", material: this.material });
    if (r.type === "error") this.app.showMessage(r.message);
  }

  /// The validation battery: one line per case and check, the worst verdict over the directions.
  async check() {
    const button = $("check");
    button.disabled = true;
    $("check-summary").textContent = "running…";
    const r = await this.app.send({ op: "check", material: this.material, samples: 20000 });
    button.disabled = false;
    if (r.type === "error") {
      $("check-summary").textContent = r.message;
      return;
    }
    const rank = { fail: 2, reported: 1, pass: 0 };
    const groups = new Map();
    for (const x of r.results) {
      const k = `${x.case}\u0000${x.check}`;
      const g = groups.get(k);
      if (!g || rank[x.verdict] > rank[g.verdict]) groups.set(k, x);
    }
    const rows = [...groups.values()].map((x) => {
      const tr = document.createElement("tr");
      tr.className = x.verdict;
      for (const v of [x.case, x.check, x.verdict, x.theta_o == null ? "–" : `${Math.round(x.theta_o)}°`, x.detail]) {
        const td = document.createElement("td");
        td.textContent = v;
        tr.append(td);
      }
      return tr;
    });
    $("check-table").tBodies[0].replaceChildren(...rows);
    $("check-table").hidden = false;
    $("check-summary").textContent = `${r.passed ? "passed" : "FAILED"}: ${r.pass} pass, ${r.fail} fail, ${r.reported} reported (${r.samples} samples)${r.note ? ` — ${r.note}` : ""}`;
    this.app.stats.check = r;
  }
}
