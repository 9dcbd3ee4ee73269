// The render view: frames of linear radiance developed with the page's exposure and display curve,
// the pinned render on the left of a movable split in compare mode, and the camera orbited by dragging.

export const VIEW = { main: 0, pinned: 1, sphere: 2, pinnedSphere: 3 };

const HEADER = 32;

/// A binary frame: the header's fields and the pixels (see crates/reflet-serve/src/frame.rs).
export function parseFrame(buffer) {
  if (buffer.byteLength < HEADER) return null;
  const h = new DataView(buffer, 0, HEADER);
  if (h.getUint32(0, true) !== 0x314c4652) return null; // "RFL1"
  const [view, version, width, height, spp, total, flags] = [4, 8, 12, 16, 20, 24, 28].map((o) => h.getUint32(o, true));
  if (buffer.byteLength !== HEADER + width * height * 12) return null;
  return { view, version, width, height, spp, total, done: (flags & 1) === 1, pixels: new Float32Array(buffer, HEADER) };
}

/// The sRGB transfer curve on [0, 1], tabulated: 4096 steps are finer than 8-bit output needs.
const SRGB = (() => {
  const t = new Uint8ClampedArray(4097);
  for (let i = 0; i <= 4096; i++) {
    const v = i / 4096;
    const s = v <= 0.0031308 ? 12.92 * v : 1.055 * Math.pow(v, 1 / 2.4) - 0.055;
    t[i] = Math.round(s * 255);
  }
  return t;
})();

/// Develops `frame` into `image` (an ImageData of the same size): ×2^exposure, then sRGB or linear.
export function develop(frame, image, exposure, linear) {
  const scale = Math.pow(2, exposure);
  const src = frame.pixels;
  const dst = image.data;
  const n = frame.width * frame.height;
  for (let i = 0, j = 0; i < n; i++, j += 4) {
    for (let c = 0; c < 3; c++) {
      let v = src[i * 3 + c] * scale;
      v = v > 0 ? (v < 1 ? v : 1) : 0;
      dst[j + c] = linear ? Math.round(v * 255) : SRGB[(v * 4096 + 0.5) | 0];
    }
    dst[j + 3] = 255;
  }
}

export class RenderView {
  constructor(canvas, stage, split, hooks) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.stage = stage;
    this.splitHandle = split;
    this.hooks = hooks;
    this.main = null;
    this.pinnedFrame = null;
    this.comparing = false;
    this.split = 0.5;
    this.exposure = 0;
    this.linear = false;
    this.images = {};
    this.gesture = 0;
    this.bindOrbit();
    this.bindSplit();
  }

  setDisplay(exposure, linear) {
    this.exposure = exposure;
    this.linear = linear;
    this.developed = {};
    this.draw();
  }

  setPinned(pinned) {
    this.comparing = !!(pinned && pinned.renders);
    this.splitHandle.hidden = !this.comparing;
    if (!this.comparing) this.pinnedFrame = null;
    this.draw();
  }

  /// A new frame: the previous image stays until this one is drawn.
  show(frame) {
    if (frame.view === VIEW.pinned) this.pinnedFrame = frame;
    else this.main = frame;
    this.draw(frame);
  }

  image(frame) {
    const key = `${frame.width}x${frame.height}`;
    if (!this.images[key]) this.images[key] = new ImageData(frame.width, frame.height);
    return this.images[key];
  }

  draw(latest) {
    const f = this.main;
    if (!f) return;
    if (this.canvas.width !== f.width || this.canvas.height !== f.height) {
      this.canvas.width = f.width;
      this.canvas.height = f.height;
    }
    const img = this.image(f);
    develop(f, img, this.exposure, this.linear);
    this.ctx.putImageData(img, 0, 0);
    const p = this.pinnedFrame;
    if (this.comparing && p && p.width === f.width && p.height === f.height) {
      const pimg = new ImageData(p.width, p.height);
      develop(p, pimg, this.exposure, this.linear);
      const w = Math.round(this.split * f.width);
      this.ctx.putImageData(pimg, 0, 0, 0, 0, w, f.height);
      this.ctx.fillStyle = "rgba(255,255,255,0.85)";
      this.ctx.fillRect(w - 1, 0, 2, f.height);
    }
    if (latest) {
      // On screen at the next animation frame.
      requestAnimationFrame(() => this.hooks.painted(latest, performance.now()));
    }
  }

  bindSplit() {
    const h = this.splitHandle;
    const place = () => (h.style.left = `${this.split * 100}%`);
    place();
    h.addEventListener("pointerdown", (e) => {
      h.setPointerCapture(e.pointerId);
      const move = (ev) => {
        const r = this.stage.getBoundingClientRect();
        this.split = Math.min(1, Math.max(0, (ev.clientX - r.left) / r.width));
        place();
        this.draw();
      };
      h.onpointermove = move;
      h.onpointerup = () => (h.onpointermove = null);
      e.stopPropagation();
    });
  }

  /// Drag: orbit the camera about its look_at point (horizontal: about the up axis; vertical: up and
  /// down, short of the poles). Wheel: move along the view direction.
  bindOrbit() {
    const c = this.canvas;
    let drag = null;
    c.addEventListener("pointerdown", (e) => {
      const cam = this.camera?.();
      if (!cam) return;
      c.setPointerCapture(e.pointerId);
      drag = { x: e.clientX, y: e.clientY, cam, gesture: ++this.gesture + Date.now() };
    });
    c.addEventListener("pointermove", (e) => {
      if (!drag) return;
      const dx = (e.clientX - drag.x) / c.clientWidth;
      const dy = (e.clientY - drag.y) / c.clientHeight;
      this.hooks.orbit(orbit(drag.cam, -dx * Math.PI, dy * Math.PI * 0.5, 1), drag.gesture);
    });
    const end = () => (drag = null);
    c.addEventListener("pointerup", end);
    c.addEventListener("pointercancel", end);
    let wheelGesture = 0;
    let wheelTimer = 0;
    c.addEventListener("wheel", (e) => {
      const cam = this.camera?.();
      if (!cam) return;
      e.preventDefault();
      if (!wheelTimer) wheelGesture = ++this.gesture + Date.now();
      clearTimeout(wheelTimer);
      wheelTimer = setTimeout(() => (wheelTimer = 0), 400);
      this.hooks.orbit(orbit(cam, 0, 0, Math.exp(Math.sign(e.deltaY) * 0.1)), wheelGesture);
    }, { passive: false });
  }
}

const sub = (a, b) => a.map((v, i) => v - b[i]);
const add = (a, b) => a.map((v, i) => v + b[i]);
const scale = (a, s) => a.map((v) => v * s);
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => scale(a, 1 / Math.hypot(...a));
const round = (v) => Math.round(v * 1e4) / 1e4;

/// The camera position after turning by `yaw` about the up axis through look_at, by `pitch` toward up,
/// and scaling its distance by `zoom`.
export function orbit(cam, yaw, pitch, zoom) {
  const up = norm(cam.up ?? [0, 1, 0]);
  const offset = sub(cam.position, cam.look_at);
  const distance = Math.hypot(...offset);
  if (!(distance > 0)) return cam.position;
  // Rodrigues' rotation about the up axis.
  const rot = (v, k, a) => add(add(scale(v, Math.cos(a)), scale(cross(k, v), Math.sin(a))), scale(k, dot(k, v) * (1 - Math.cos(a))));
  let o = rot(offset, up, yaw);
  const elevation = Math.asin(Math.max(-1, Math.min(1, dot(norm(o), up))));
  const target = Math.max(-1.45, Math.min(1.45, elevation + pitch));
  const side = cross(up, norm(o));
  if (Math.hypot(...side) > 1e-6) o = rot(o, norm(side), -(target - elevation));
  return add(cam.look_at, scale(norm(o), distance * zoom)).map(round);
}
