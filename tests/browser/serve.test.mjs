// Browser tests of `reflet serve` in a real headless Chromium: the page loads and shows the render, the
// gold's roughness slider dims its highlight, a model toggles, an invalid value shows the file parser's
// message and changes nothing, Save writes the file and a reload shows it, the camera orbits, the BRDF
// panel draws and runs the battery, compare mode splits the render.
//
// UPDATE_SCREENSHOTS=1 writes the screenshots into docs/images/ (else into target/browser/).

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { readFileSync, mkdirSync } from "node:fs";
import { join } from "node:path";
import { ROOT, serve, browser, converged, peak, dragSlider, settled } from "./harness.mjs";

const SHOTS = process.env.UPDATE_SCREENSHOTS ? join(ROOT, "docs/images") : join(ROOT, "target/browser");
mkdirSync(SHOTS, { recursive: true });

let server, chrome, page;
const errors = [];

before(async () => {
  server = await serve();
  chrome = await browser();
  page = await chrome.context.newPage();
  page.on("pageerror", (e) => errors.push(e.message));
  page.on("console", (m) => m.type() === "error" && errors.push(m.text()));
  await page.goto(server.url);
});

after(async () => {
  await chrome?.close();
  await server?.stop();
});

const state = () => page.evaluate(() => window.reflet.state);
const roughnessSlider = 'input[type=range][data-key="materials.sphere.roughness"]';

test("the page loads and shows the first image, then the converged render", async () => {
  await page.waitForFunction(() => window.reflet?.stats.frames > 0, null, { timeout: 60000 });
  await converged(page);
  const s = await state();
  assert.equal(s.file, "fig4.toml");
  assert.equal(await page.locator("#file").textContent(), "fig4.toml");
  const shown = await page.evaluate(() => {
    const c = document.getElementById("view");
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let lit = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] > 200 && d[i + 1] > 150) lit++;
    return { w: c.width, h: c.height, lit };
  });
  assert.deepEqual([shown.w, shown.h], [600, 400]);
  assert.ok(shown.lit > 50, `the gold highlight is on the canvas (${shown.lit} bright pixels)`);
  await page.waitForFunction(() => (window.reflet.stats.lab ?? 0) > 0, null, { timeout: 60000 });
  await page.screenshot({ path: join(SHOTS, "serve-page.png"), fullPage: true });
  assert.deepEqual(errors, []);
});

test("moving the gold's roughness slider dims its highlight", async () => {
  const v0 = await converged(page);
  const before = await peak(page);
  const lobeBefore = await page.evaluate(() => window.reflet.stats.peak[0]);
  await dragSlider(page, roughnessSlider, 0.85);
  await settled(page, v0);
  const s = await state();
  const r = s.desc.materials.sphere.roughness;
  assert.ok(r > 0.7, `the slider set roughness ${r}`);
  assert.ok(s.can_undo, "the drag is an undo step");
  await converged(page, s.version);
  const after = await peak(page);
  assert.ok(after < 0.7 * before, `the highlight's peak falls: ${before} → ${after}`);
  await page.waitForFunction((p) => window.reflet.stats.peak[0] < p, lobeBefore, { timeout: 30000 });
  // One drag, one step: undo brings back 0.3.
  await page.click("#undo");
  await page.waitForFunction(() => window.reflet.state.desc.materials.sphere.roughness === 0.3);
});

test("a model toggles: the red plane becomes an EON Oren-Nayar", async () => {
  await page.selectOption("#materials", "red");
  await page.selectOption('select[data-key="materials.red.type"]', "oren-nayar");
  await page.waitForFunction(() => window.reflet.state.desc.materials.red.type === "oren-nayar");
  assert.equal(await page.locator('input[type=range][data-key="materials.red.sigma"]').count(), 1, "qualitative: sigma");
  const v = (await state()).version;
  await page.selectOption('select[data-key="materials.red.model"]', "eon");
  await page.waitForFunction((v) => window.reflet.state.version > v && window.reflet.state.desc.materials.red.model === "eon", v);
  await page.waitForSelector('input[type=range][data-key="materials.red.roughness"]');
  assert.equal(await page.locator('[data-key="materials.red.sigma"]').count(), 0, "eon takes roughness, not sigma");
  const text = (await state()).text;
  assert.match(text, /\[materials\.red\]\ntype = "oren-nayar"\nreflectance = \[1, 0, 0\]\nmodel = "eon"/);
  await converged(page, (await state()).version);
  await page.click("#undo");
  await page.click("#undo");
  await page.waitForFunction(() => window.reflet.state.desc.materials.red.type === "lambert");
  await page.selectOption("#materials", "sphere");
});

test("an invalid value shows the file parser's message inline and changes nothing", async () => {
  await page.waitForSelector(roughnessSlider);
  const before = await state();
  const box = page.locator('input[type=number][data-key="materials.sphere.roughness#box"]');
  await box.fill("1.5");
  await box.press("Enter");
  const error = page.locator('.field-error[data-key="materials.sphere.roughness"]');
  await error.waitFor({ state: "visible" });
  const message = await error.textContent();
  assert.match(message, /fig4\.toml:\d+:\d+: materials\.sphere\.roughness: 1\.5 is not in \[0, 1\] \(help: /);
  const after = await state();
  assert.equal(after.version, before.version, "nothing changed");
  assert.equal(after.text, before.text);
  await page.screenshot({ path: join(SHOTS, "serve-invalid.png"), clip: await page.locator(".editor").boundingBox() });
});

test("Save writes the file back with its comments; a reload shows the saved scene", async () => {
  const v0 = (await state()).version;
  await dragSlider(page, roughnessSlider, 0.5, 4);
  await settled(page, v0);
  assert.ok((await state()).dirty);
  const r = (await state()).desc.materials.sphere.roughness;
  await page.click("#save");
  await page.waitForFunction(() => !window.reflet.state.dirty);
  const saved = readFileSync(server.file, "utf8");
  assert.match(saved, new RegExp(`roughness = ${r}\\s+# sigma; alpha = sigma\\^2`));
  assert.match(saved, /^# Figure 4c/);
  await page.reload();
  await page.waitForFunction(() => window.reflet?.state != null);
  await page.waitForSelector(roughnessSlider);
  assert.equal(Number(await page.locator(roughnessSlider).inputValue()), r);
  await converged(page);
});

test("dragging the view orbits the camera", async () => {
  const before = await state();
  const canvas = await page.locator("#view").boundingBox();
  const [x, y] = [canvas.x + canvas.width / 2, canvas.y + canvas.height / 2];
  await page.mouse.move(x, y);
  await page.mouse.down();
  await page.mouse.move(x + canvas.width * 0.15, y - canvas.height * 0.1, { steps: 8 });
  await page.mouse.up();
  await page.waitForFunction((v) => window.reflet.state.version > v, before.version);
  const after = await state();
  const [p0, p1] = [before.desc.camera.position, after.desc.camera.position];
  assert.notDeepEqual(p1, p0, "the camera moved");
  const d = (p) => Math.hypot(...p.map((c, i) => c - after.desc.camera.look_at[i]));
  assert.ok(Math.abs(d(p1) - d(p0)) < 1e-3 * d(p0), "about the look_at point, at the same distance");
  await converged(page, after.version);
  await page.screenshot({ path: join(SHOTS, "serve-orbit.png"), clip: await page.locator(".render").boundingBox() });
  await page.click("#undo");
  await page.waitForFunction((p) => JSON.stringify(window.reflet.state.desc.camera.position) === JSON.stringify(p), p0);
});

test("the BRDF panel runs the battery; compare mode overlays the lobes and splits the render", async () => {
  await page.click("#check");
  await page.waitForFunction(() => window.reflet.stats.check != null, null, { timeout: 120000 });
  assert.match(await page.locator("#check-summary").textContent(), /^passed: \d+ pass, 0 fail/);
  await page.click("#pin");
  await page.waitForFunction(() => window.reflet.state.pinned?.material === "sphere");
  const box = page.locator('input[type=number][data-key="materials.sphere.roughness#box"]');
  await box.fill("0.9");
  await box.press("Enter");
  await page.waitForFunction(() => window.reflet.state.desc.materials.sphere.roughness === 0.9);
  const v = await page.evaluate(() => window.reflet.state.version);
  await converged(page, v);
  await page.waitForFunction(() => window.reflet.view.pinnedFrame?.done && window.reflet.lab.data?.pinned != null, null, { timeout: 60000 });
  assert.ok(await page.locator("#split").isVisible(), "the A|B handle is shown");
  const halves = await page.evaluate(() => {
    const c = document.getElementById("view");
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let left = 0, right = 0;
    for (let y = 0; y < c.height; y++)
      for (let x = 0; x < c.width; x++) {
        const v = d[(y * c.width + x) * 4];
        if (x < c.width / 2) left = Math.max(left, v);
        else right = Math.max(right, v);
      }
    return { left, right };
  });
  assert.ok(halves.left > halves.right, `A (pinned, roughness 0.5) has the brighter highlight: ${JSON.stringify(halves)}`);
  await page.screenshot({ path: join(SHOTS, "serve-compare.png"), fullPage: true });
  await page.click("#pin");
  await page.waitForFunction(() => window.reflet.state.pinned == null);
  assert.deepEqual(errors, []);
});
