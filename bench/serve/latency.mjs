// Benchmark of `reflet serve` measured in the browser (headless Chromium): the latency from a parameter
// change to the first new image on screen, for the seed's Figure 4 (metalness 1) at 600 × 400, and the
// progressive updates per second.
//
//   bash tests/suites/browser.sh            # once: installs Chromium and playwright-core, builds reflet
//   node bench/serve/latency.mjs [--edits 40]
//
// A change is timed from the moment the page sends it (the slider's own handler, `editor.set`) to the
// animation frame after the first image of the new scene is drawn on the canvas (app.js, `painted`).
// "idle": each change waits for the previous render to finish; "dragging": changes every 30 ms, as a
// slider drag sends them, each cancelling the pass in flight.

import { serve, browser, converged } from "../../tests/browser/harness.mjs";
import { cpus, loadavg } from "node:os";

const arg = (name, fallback) => {
  const i = process.argv.indexOf(`--${name}`);
  return i > 0 ? Number(process.argv[i + 1]) : fallback;
};
const EDITS = arg("edits", 40);

const stats = (xs) => {
  const s = [...xs].sort((a, b) => a - b);
  const q = (p) => s[Math.min(s.length - 1, Math.floor(p * s.length))];
  return { n: s.length, min: s[0], median: q(0.5), p90: q(0.9), max: s[s.length - 1] };
};
const ms = (x) => `${x.toFixed(1)} ms`;

const server = await serve();
const chrome = await browser();
try {
  const page = await chrome.context.newPage();
  await page.goto(server.url);
  await converged(page);
  const set = (key, value, gesture) =>
    page.evaluate(([k, v, g]) => window.reflet.editor.set(k, v, g), [key, value, gesture ?? null]);
  const latencies = () => page.evaluate(() => window.reflet.stats.latencies.splice(0));
  await latencies();

  // Idle: one change at a time, each after the render converged.
  for (let i = 0; i < EDITS; i++) {
    await set(["materials", "sphere", "roughness"], i % 2 ? 0.3 : 0.35 + 0.01 * (i % 10));
    await converged(page, await page.evaluate(() => window.reflet.state.version));
  }
  const idle = stats(await latencies());

  // Dragging: a change every 30 ms, the render never idle.
  for (let i = 0; i < EDITS; i++) {
    await set(["materials", "sphere", "roughness"], 0.2 + 0.6 * (i / EDITS), 99);
    await page.waitForTimeout(30);
  }
  await converged(page, await page.evaluate(() => window.reflet.state.version));
  const dragging = stats(await latencies());

  // Progressive updates: images painted per second while a render converges.
  const rate = async (spp) => {
    await set(["render", "spp"], spp);
    const version = await page.evaluate(() => window.reflet.state.version);
    const t0 = await page.evaluate(() => performance.now());
    await converged(page, version);
    return page.evaluate(
      ([v, t0]) => {
        const p = window.reflet.stats.painted.filter((q) => q.version === v && q.time >= t0);
        const last = p[p.length - 1];
        return { frames: p.length, seconds: (last.time - t0) / 1000, spp: last.spp };
      },
      [version, t0],
    );
  };
  const at32 = await rate(32);
  const at1024 = await rate(1024);

  console.log(`machine: ${cpus().length} cores, load average ${loadavg().map((l) => l.toFixed(1)).join(" ")}`);
  console.log(`latency, change → first new image on screen (Figure 4c, 600×400, 32 spp, passes of 4 spp):`);
  for (const [name, s] of [["idle", idle], ["dragging", dragging]]) {
    console.log(`  ${name.padEnd(8)} n=${s.n} min ${ms(s.min)}, median ${ms(s.median)}, p90 ${ms(s.p90)}, max ${ms(s.max)}`);
  }
  for (const [spp, r] of [[32, at32], [1024, at1024]]) {
    console.log(`  progressive, ${spp} spp: ${r.frames} images in ${r.seconds.toFixed(2)} s = ${(r.frames / r.seconds).toFixed(1)} updates/s`);
  }
} finally {
  await chrome.close();
  await server.stop();
}
