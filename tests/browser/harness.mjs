// What the browser tests and the latency benchmark share: a `reflet serve` of a scene copied into a
// temporary folder, and Debian's Chromium, headless, driven by playwright-core.

import { spawn } from "node:child_process";
import { mkdtempSync, copyFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, resolve, dirname, basename } from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

export const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), "../..");
export const REFLET = process.env.REFLET ?? join(ROOT, "target/release/reflet");
export const CHROMIUM = process.env.CHROMIUM ?? "/usr/bin/chromium";

/// Starts `reflet serve` on a copy of `scene` (relative to the repository) on a free port; resolves
/// with { url, file, folder, stop }. `text` replaces the scene's text; `files` (absolute paths) are
/// copied beside it.
export async function serve(scene = "scenes/seed/fig4c-cook-torrance-metal1.toml", { text, files = [] } = {}) {
  const folder = mkdtempSync(join(tmpdir(), "reflet-browser-"));
  const file = join(folder, "fig4.toml");
  if (text === undefined) copyFileSync(join(ROOT, scene), file);
  else writeFileSync(file, text);
  for (const f of files) copyFileSync(f, join(folder, basename(f)));
  const child = spawn(REFLET, ["serve", file, "--port", "0"], { stdio: ["ignore", "pipe", "pipe"] });
  let err = "";
  child.stderr.on("data", (d) => (err += d));
  const url = await new Promise((ok, fail) => {
    let out = "";
    const timer = setTimeout(() => fail(new Error(`reflet serve printed no URL in 30 s: ${out} ${err}`)), 30000);
    child.stdout.on("data", (d) => {
      out += d;
      const m = out.match(/open (http:\/\/\S+)/);
      if (m) {
        clearTimeout(timer);
        ok(m[1]);
      }
    });
    child.on("exit", (code) => fail(new Error(`reflet serve exited (${code}): ${err}`)));
  });
  const stop = async () => {
    if (child.exitCode == null) {
      child.kill("SIGINT");
      await new Promise((ok) => {
        const t = setTimeout(() => {
          child.kill("SIGKILL");
          ok();
        }, 5000);
        child.on("exit", () => {
          clearTimeout(t);
          ok();
        });
      });
    }
    rmSync(folder, { recursive: true, force: true });
  };
  return { url, file, folder, stop };
}

/// Chromium, headless, with an empty profile and nothing reaching out to the network.
export async function browser({ width = 1400, height = 1000 } = {}) {
  const profile = mkdtempSync(join(tmpdir(), "reflet-chromium-"));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    viewport: { width, height },
    args: [
      "--headless",
      "--no-sandbox",
      "--disable-gpu",
      "--disable-quic",
      "--no-first-run",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
    ],
  });
  const close = async () => {
    await context.close();
    rmSync(profile, { recursive: true, force: true });
  };
  return { context, close };
}

/// Waits until the page shows a complete render of at least `version`.
export async function converged(page, version = 0) {
  await page.waitForFunction(
    (v) => {
      const f = window.reflet?.view?.main;
      return f && f.done && f.version >= v && window.reflet.stats.painted.some((p) => p.version === f.version && p.spp === f.spp);
    },
    version,
    { timeout: 60000 },
  );
  return page.evaluate(() => window.reflet.view.main.version);
}

/// The largest linear value of the current render (the highlight's peak).
export function peak(page) {
  return page.evaluate(() => {
    const p = window.reflet.view.main.pixels;
    let m = 0;
    for (let i = 0; i < p.length; i += 3) m = Math.max(m, 0.2126 * p[i] + 0.7152 * p[i + 1] + 0.0722 * p[i + 2]);
    return m;
  });
}

/// Waits until the edits of a drag have all arrived: the scene's version has passed `after` and stays the
/// same over three polls 300 ms apart (a drag sends several edits, and the page echoes each one back into
/// the slider, so neither the slider nor one version number says the drag is over).
export async function settled(page, after = -1) {
  let last = -1;
  let same = 0;
  for (;;) {
    const v = await page.evaluate(() => window.reflet.state.version);
    same = v > after && v === last ? same + 1 : 0;
    if (same >= 2) return v;
    last = v;
    await page.waitForTimeout(300);
  }
}

/// Drags the range input `selector` from where it is to the fraction `to` of its track.
export async function dragSlider(page, selector, to, steps = 12) {
  const slider = page.locator(selector);
  const box = await slider.boundingBox();
  const { min, max, value } = await slider.evaluate((e) => ({ min: Number(e.min), max: Number(e.max), value: Number(e.value) }));
  const y = box.y + box.height / 2;
  const x = (f) => box.x + 8 + f * (box.width - 16);
  await page.mouse.move(x((value - min) / (max - min)), y);
  await page.mouse.down();
  await page.mouse.move(x(to), y, { steps });
  await page.mouse.up();
}
