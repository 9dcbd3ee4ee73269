// The editor: controls made from the scene schema (GET api/schema, the library's scene::schema) for the
// selected material, the lights and the camera. Every change is an `edit` operation; a value the scene
// file's parser or builder refuses shows its message under the field and changes nothing.

const $ = (id) => document.getElementById(id);

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") e.className = v;
    else if (k.startsWith("on")) e[k] = v;
    else if (v !== undefined && v !== null && v !== false) e.setAttribute(k, v === true ? "" : v);
  }
  for (const c of children) if (c != null) e.append(c);
  return e;
}

const linearToSrgb = (v) => (v <= 0.0031308 ? 12.92 * v : 1.055 * Math.pow(v, 1 / 2.4) - 0.055);
const srgbToLinear = (v) => (v <= 0.04045 ? v / 12.92 : Math.pow((v + 0.055) / 1.055, 2.4));
const hex = (rgb) => "#" + rgb.map((v) => Math.round(Math.min(1, Math.max(0, linearToSrgb(v))) * 255).toString(16).padStart(2, "0")).join("");
const fromHex = (h) => [1, 3, 5].map((i) => Math.round(srgbToLinear(parseInt(h.slice(i, i + 2), 16) / 255) * 1e4) / 1e4);
const triple = (v) => (Array.isArray(v) ? v : typeof v === "number" ? [v, v, v] : null);
const round = (v, step) => {
  const digits = Math.max(0, Math.min(6, Math.ceil(-Math.log10(step)) + 1));
  return Number(Number(v).toFixed(digits));
};

export class Editor {
  constructor(app) {
    this.app = app;
    this.selected = null;
    this.gesture = 0;
    this.list = $("materials");
    this.list.onchange = () => this.select(this.list.value);
    // Controls are rebuilt from each state, but not under a pointer that drags one of them.
    this.interacting = false;
    document.querySelector(".editor").addEventListener("pointerdown", () => (this.interacting = true));
    window.addEventListener("pointerup", () => {
      this.interacting = false;
      if (this.stale) {
        this.stale = false;
        this.render(this.app.state);
      }
    });
  }

  schema() {
    return this.app.schema;
  }

  select(name) {
    this.selected = name;
    this.render(this.app.state);
    this.app.lab.select(name);
  }

  /// The state changed: rebuild the controls (keeping the focus's field and the errors shown).
  update(state, previous) {
    const names = Object.keys(state.desc.materials);
    if (!this.selected || !names.includes(this.selected)) {
      const firstObject = state.desc.objects.find((o) => o.material && names.includes(o.material));
      this.selected = firstObject ? firstObject.material : names[0];
      this.app.lab.select(this.selected);
    }
    if (!previous || Object.keys(previous.desc.materials).join() !== names.join()) {
      this.list.replaceChildren(...names.map((n) => el("option", { value: n }, n)));
    }
    this.list.value = this.selected;
    this.render(state);
  }

  render(state) {
    if (!state || !this.schema()) return;
    if (this.interacting) {
      this.stale = true;
      return;
    }
    const active = document.activeElement?.dataset?.key;
    const errors = new Map([...document.querySelectorAll(".field-error:not([hidden])")].map((e) => [e.dataset.key, e.textContent]));
    const m = state.desc.materials[this.selected];
    $("material-editor").replaceChildren(m ? this.materialForm(this.selected, m, state) : el("p", {}, "no material"));
    $("lights-editor").replaceChildren(...state.desc.lights.map((l, i) => this.lightForm(i, l)));
    $("camera-editor").replaceChildren(this.tableForm("camera", this.schema().camera, state.desc.camera));
    for (const [key, text] of errors) this.showError(key, text);
    if (active) document.querySelector(`[data-key="${CSS.escape(active)}"]`)?.focus();
  }

  materialForm(name, m, state) {
    const s = this.schema();
    const prefix = ["materials", name];
    const type = s.materials.find((t) => t.name === m.type);
    const select = el("select", { "data-key": `materials.${name}.type`, "aria-label": "type" },
      ...s.materials.map((t) => el("option", { value: t.name, selected: t.name === m.type }, t.name)));
    select.onchange = () => this.set([...prefix, "type"], select.value);
    const pinned = state.pinned?.material === name;
    return el("div", { class: "form" },
      el("div", { class: "row" }, el("label", {}, "type"), select, this.errorLine(`materials.${name}.type`)),
      el("p", { class: "doc" }, type?.doc ?? ""),
      ...(type ? [...type.fields, ...s.material_common].map((f) => this.control(prefix, f, m)) : []),
      pinned ? el("p", { class: "doc" }, "pinned: compare mode shows it as A") : null);
  }

  lightForm(i, l) {
    const t = this.schema().lights.find((t) => t.name === l.type);
    if (!t) return el("p", {}, `light ${i}: ${l.type}`);
    return el("fieldset", {}, el("legend", {}, `lights[${i}] — ${l.type}`), ...t.fields.filter((f) => f.key in l || f.default != null).map((f) => this.control(["lights", i], f, l)));
  }

  tableForm(name, table, values) {
    return el("div", { class: "form" }, ...table.fields.map((f) => this.control([name], f, values)));
  }

  /// One field's control; `values` is the table (with serde's defaults written in).
  control(prefix, f, values) {
    const path = [...prefix, f.key];
    const key = keyText(path);
    const given = values[f.key];
    const applies = !f.when || (f.when[1].length === 0 ? f.when[0] in values : f.when[1].includes(values[f.when[0]] ?? defaultOf(this, values, f.when[0])));
    if (!applies) return null;
    const value = given ?? f.default;
    const row = el("div", { class: "row", title: f.doc });
    row.append(el("label", { for: `f-${key}` }, f.key));
    if (value != null && typeof value === "object" && !Array.isArray(value) || typeof value === "string" && f.kind !== "choice") {
      row.append(el("span", { class: "doc" }, "a texture: edit it in the file"));
      return row;
    }
    if (value == null) {
      // Optional and absent: a button sets it to a starting value.
      const start = f.kind === "bool" ? true : f.kind === "choice" ? f.options[0] : f.kind === "number" ? (f.min ?? 0) : f.kind === "albedo" ? [0.5, 0.5, 0.5] : [1, 1, 1];
      row.append(el("button", { class: "small", onclick: () => this.set(path, start), "data-key": key }, "set"), el("span", { class: "doc" }, f.doc));
      row.append(this.errorLine(key));
      return row;
    }
    row.append(this.input(path, key, f, value));
    if (given != null && !f.required && f.default == null) {
      row.append(el("button", { class: "small", title: "remove: back to the default", onclick: () => this.set(path, null) }, "×"));
    }
    row.append(this.errorLine(key));
    return row;
  }

  input(path, key, f, value) {
    const id = `f-${key}`;
    if (f.kind === "choice") {
      const s = el("select", { id, "data-key": key }, ...f.options.map((o) => el("option", { value: o, selected: o === value }, o)));
      s.onchange = () => this.set(path, s.value);
      return s;
    }
    if (f.kind === "bool") {
      const c = el("input", { id, type: "checkbox", "data-key": key, checked: !!value });
      c.onchange = () => this.set(path, c.checked);
      return c;
    }
    if (f.kind === "number") return this.numberInput(path, key, f, value, id);
    const rgb = triple(value) ?? [0, 0, 0];
    const wrap = el("span", { class: "triple" });
    const numbers = rgb.map((v, c) => {
      const n = el("input", { type: "number", step: "any", value: round(v, 1e-4), "data-key": c === 0 ? key : `${key}#${c}`, "aria-label": `${f.key}[${c}]` });
      n.onchange = () => {
        const next = numbers.map((x) => Number(x.value));
        if (next.some((x) => !Number.isFinite(x))) return this.showError(key, "give three numbers");
        this.set(path, next);
      };
      return n;
    });
    if (f.kind === "albedo") {
      const picker = el("input", { id, type: "color", value: hex(rgb), title: "colour (sRGB on screen; the file holds linear values)" });
      picker.onchange = () => this.set(path, fromHex(picker.value));
      wrap.append(picker);
    } else if (f.kind === "rgb") {
      // One slider scales the colour, keeping its hue.
      const top = Math.max(...rgb);
      const hue = top > 0 ? rgb.map((v) => v / top) : [1, 1, 1];
      const s = el("input", { id, type: "range", min: 0, max: Math.max(f.slider_max, top), step: "any", value: top, "data-key": `${key}#scale`, title: "intensity" });
      const gesture = ++this.gesture;
      s.oninput = () => this.set(path, hue.map((h) => round(h * Number(s.value), 1e-3)), gesture);
      wrap.append(s);
    }
    wrap.append(...numbers);
    return wrap;
  }

  numberInput(path, key, f, value, id) {
    const step = f.integer ? 1 : (f.slider_max - f.slider_min) / 1000;
    const lo = f.slider_min;
    const hi = Math.max(f.slider_max, Number(value));
    const slider = el("input", { id, type: "range", min: lo, max: hi, step, value, "data-key": key, "aria-label": f.key });
    const box = el("input", { type: "number", step: f.integer ? 1 : "any", value, "data-key": `${key}#box`, "aria-label": `${f.key} value` });
    const gesture = () => (this.dragGesture = this.dragGesture ?? ++this.gesture + Date.now());
    slider.oninput = () => {
      const v = round(Number(slider.value), step);
      box.value = v;
      this.set(path, v, gesture());
    };
    slider.onchange = () => (this.dragGesture = null);
    box.onchange = () => {
      const v = Number(box.value);
      if (box.value.trim() === "" || !Number.isFinite(v)) return this.showError(key, `${f.key}: give a number`);
      this.set(path, v);
    };
    return el("span", { class: "number" }, slider, box);
  }

  errorLine(key) {
    return el("div", { class: "field-error", "data-key": key, hidden: true, role: "alert" });
  }

  showError(key, text) {
    const e = document.querySelector(`.field-error[data-key="${CSS.escape(key)}"]`);
    if (e) {
      e.textContent = text;
      e.hidden = !text;
    } else if (text) this.app.showMessage(text);
  }

  /// Sends the edit; the reply's error goes under the field.
  async set(path, value, gesture) {
    const key = keyText(path);
    const reply = await this.app.edit(path, value, gesture);
    this.showError(key, reply.type === "error" ? reply.message : "");
    return reply;
  }
}

function defaultOf(editor, values, key) {
  const s = editor.schema();
  const t = s.materials.find((t) => t.name === values.type) ?? s.lights.find((t) => t.name === values.type);
  return t?.fields.find((f) => f.key === key)?.default;
}

/// `materials.gold.roughness`, `lights[0].intensity`.
export function keyText(path) {
  return path.map((p, i) => (typeof p === "number" ? `[${p}]` : i === 0 ? p : `.${p}`)).join("");
}
