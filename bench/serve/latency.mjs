// Benchmark of `reflet serve` measured in the browser (headless Chromium): the latency from a parameter
// change to the first new image on screen, and the progressive updates per second, at 600 × 400.
//
//   bash tests/suites/browser.sh            # once: installs Chromium and playwright-core, builds reflet
//   node bench/serve/latency.mjs [--scene fig4|bunny] [--edits 30] [--progressive 32,1024]
//   REFLET=path/to/other/reflet node bench/serve/latency.mjs ...   # another build, for an A/B run
//
// Scenes: `fig4` is the seed's Figure 4c (a gold sphere on a plane, metalness 1); `bunny` is
// scenes/bunny-cook-torrance.toml, the Stanford bunny (31 599 triangles, read from ../shared/data/ or
// $REFLET_SHARED/data/, copied beside the scene in a temporary folder).
//
// A change is timed from the moment the page sends it (the slider's own handler, `editor.set`) to the
// animation frame after the first image of the new scene is drawn on the canvas (app.js, `painted`).
// "material": the roughness, each change after the previous render converged (rebuilt in place);
// "light": the light's intensity, likewise (the scene rebuilt from its description, meshes reused);
// "dragging": a roughness change every 30 ms, as a slider drag sends them, each cancelling the pass in
// flight.

import { serve, browser, converged, ROOT } from "../../tests/browser/harness.mjs";
import { cpus, loadavg } from "node:os";
import { existsSync, readFileSync } from "node:fs";
import { basename, join } from "node:path";

const arg = (name, fallback) => {
  const i = process.argv.indexOf(`--${name}`);
  return i > 0 ? process.argv[i + 1] : fallback;
};
const EDITS = Number(arg("edits", 30));
const SCENE = arg("scene", "fig4");
const PROGRESSIVE = arg("progressive", SCENE === "fig4" ? "32,1024" : "")
  .split(",")
  .filter(Boolean)
  .map(Number);

const scenes = {
  fig4: { material: "sphere", options: {} },
  bunny: () => {
    const mesh = join(process.env.REFLET_SHARED ?? join(ROOT, "../shared"), "data/Bunny.obj");
    if (!existsSync(mesh)) throw new Error(`${mesh} is absent: set REFLET_SHARED to the folder holding data/Bunny.obj`);
    const text = readFileSync(join(ROOT, "scenes/bunny-cook-torrance.toml"), "utf8").replace(
      /file = "[^"]*Bunny\.obj"/,
      `file = "${basename(mesh)}"`,
    );
    return { material: "bunny", options: { text, files: [mesh] } };
  },
};
const scene = typeof scenes[SCENE] === "function" ? scenes[SCENE]() : scenes[SCENE];
if (!scene) throw new Error(`--scene: one of ${Object.keys(scenes).join(", ")}`);

const stats = (xs) => {
  const s = [...xs].sort((a, b) => a - b);
  const q = (p) => s[Math.min(s.length - 1, Math.floor(p * s.length))];
  return { n: s.length, min: s[0], median: q(0.5), p90: q(0.9), max: s[s.length - 1] };
};
const ms = (x) => `${x.toFixed(1)} ms`;

const server = await serve(undefined, scene.options);
const chrome = await browser();
try {
  const page = await chrome.context.newPage();
  await page.goto(server.url);
  await converged(page);
  const set = (key, value, gesture) =>
    page.evaluate(([k, v, g]) => window.reflet.editor.set(k, v, g), [key, value, gesture ?? null]);
  const latencies = () => page.evaluate(() => window.reflet.stats.latencies.splice(0));
  const version = () => page.evaluate(() => window.reflet.state.version);
  const roughness = ["materials", scene.material, "roughness"];
  await latencies();

  // One change at a time, each after the render converged.
  const idle = async (key, value) => {
    for (let i = 0; i < EDITS; i++) {
      await set(key, value(i));
      await converged(page, await version());
    }
    return stats(await latencies());
  };
  const material = await idle(roughness, (i) => (i % 2 ? 0.3 : 0.35 + 0.01 * (i % 10)));
  const light = await idle(["lights", 0, "intensity"], (i) => Array(3).fill(i % 2 ? 60 : 50 + (i % 10)));

  // Dragging: a change every 30 ms, the render never idle.
  for (let i = 0; i < EDITS; i++) {
    await set(roughness, 0.2 + 0.6 * (i / EDITS), 99);
    await page.waitForTimeout(30);
  }
  await converged(page, await version());
  const dragging = stats(await latencies());

  // Progressive updates: images painted per second while a render of `spp` converges after a change.
  const rate = async (spp) => {
    await set(["render", "spp"], spp);
    await converged(page, await version());
    const t0 = await page.evaluate(() => performance.now());
    await set(roughness, 0.25 + 0.01 * spp ** 0.5);
    const v = await version();
    await converged(page, v);
    return page.evaluate(
      ([v, t0]) => {
        const p = window.reflet.stats.painted.filter((q) => q.version === v && q.time >= t0);
        const last = p[p.length - 1];
        return { frames: p.length, seconds: (last.time - t0) / 1000, spp: last.spp };
      },
      [v, t0],
    );
  };
  const progressive = [];
  for (const spp of PROGRESSIVE) progressive.push([spp, await rate(spp)]);

  console.log(`reflet: ${process.env.REFLET ?? "target/release/reflet"}; scene: ${SCENE}`);
  console.log(`machine: ${cpus().length} cores, load average ${loadavg().map((l) => l.toFixed(1)).join(" ")}`);
  console.log(`latency, change → first new image on screen (600×400, 32 spp):`);
  for (const [name, s] of [["material", material], ["light", light], ["dragging", dragging]]) {
    console.log(`  ${name.padEnd(8)} n=${s.n} min ${ms(s.min)}, median ${ms(s.median)}, p90 ${ms(s.p90)}, max ${ms(s.max)}`);
  }
  for (const [spp, r] of progressive) {
    console.log(`  progressive, ${spp} spp: ${r.frames} images in ${r.seconds.toFixed(2)} s = ${(r.frames / r.seconds).toFixed(1)} updates/s`);
  }
} finally {
  await chrome.close();
  await server.stop();
}
