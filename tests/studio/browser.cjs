// Drives `relievo studio` in headless Chromium over the DevTools protocol (puppeteer-core with
// the system's Chromium), for tests/studio_browser.rs. Usage:
//   PUPPETEER_CORE=<dir of puppeteer-core> CHROMIUM=<binary> node browser.cjs URL [SHOTS_DIR]
// Prints one JSON line `RESULT {...}` with what it saw; the Rust test asserts on it and on
// the files.
'use strict';
const puppeteer = require(process.env.PUPPETEER_CORE);

const url = process.argv[2];
const shots = process.argv[3] || null;
// Pixels on strokes (the test picks them from the stroke set's label map).
const [sx, sy] = (process.env.CUE_SLOPE || '33,50').split(',').map(Number);
const [cx, cy] = (process.env.CUE_CURV || '80,60').split(',').map(Number);
const out = { consoleErrors: [], steps: {} };
let pageRef = null;
const inFlight = new Map();

async function main() {
  const browser = await puppeteer.launch({
    executablePath: process.env.CHROMIUM,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
      '--disable-dev-shm-usage', '--no-first-run', '--disable-background-networking', '--disable-component-update',
      '--disable-sync', '--window-size=1500,1150'],
    defaultViewport: { width: 1500, height: 1150 },
  });
  try {
    const page = await browser.newPage();
    pageRef = page;
    page.on('console', (m) => { if (m.type() === 'error') out.consoleErrors.push(m.text()); });
    page.on('pageerror', (e) => out.consoleErrors.push(`pageerror: ${e.message}`));
    // Requests still in flight, to say which one a timed-out step waited on.
    const t0 = Date.now();
    page.on('request', (r) => inFlight.set(r, Date.now() - t0));
    page.on('requestfinished', (r) => inFlight.delete(r));
    page.on('requestfailed', (r) => inFlight.delete(r));
    page.on('requestfailed', (r) => {
      // An EventSource torn down when the browser closes is not a page error.
      // A load the page itself cancelled (a newer relief replacing one in flight) is not one.
      const why = r.failure()?.errorText;
      if (!r.url().includes('/api/events') && why !== 'net::ERR_ABORTED') out.consoleErrors.push(`request failed: ${r.url()} ${why}`);
    });
    await page.goto(url, { waitUntil: 'load' });
    // The graph, its outputs, the relief and the stroke overlay are shown.
    await page.waitForFunction(() => window.studio && window.studio.ready && window.studio.reliefLoads > 0 &&
      document.querySelector('#cue-editor img')?.naturalWidth > 0 &&
      [...document.querySelectorAll('#gallery img')].some((i) => i.complete && i.naturalWidth > 0), { timeout: 60000 });
    out.steps.nodes = await page.$$eval('#diagram .node', (ns) => ns.map((n) => n.dataset.id));

    const digest = (node) => page.evaluate(async (node) => {
      const img = document.querySelector(`#gallery figure[data-node="${node}"] img`);
      const buf = await (await fetch(img.src)).arrayBuffer();
      const h = await crypto.subtle.digest('SHA-256', buf);
      return [...new Uint8Array(h)].map((b) => b.toString(16).padStart(2, '0')).join('');
    }, node);
    const timings = () => page.evaluate(() => window.studio.timings.length);

    // 1. A parameter through its control: relief.compose's depth_mm, typed into its box.
    const previewBefore = await digest('save_preview');
    await page.click('#diagram .node[data-id="relief"]');
    await page.waitForSelector('#panel input[name="depth_mm"]');
    out.steps.panelKind = await page.$eval('#panel .kind', (e) => e.textContent);
    out.steps.depthBefore = await page.$eval('#panel input[name="depth_mm"]', (e) => e.value);
    if (shots) {
      await page.hover('#diagram .node[data-id="relief"]');
      await (await page.$('#graph-view')).screenshot({ path: `${shots}/studio_graph.png` });
    }
    let n = await timings();
    await page.click('#panel input[name="depth_mm"]', { clickCount: 3 });
    await page.keyboard.type('12');
    await page.keyboard.press('Tab');
    await page.waitForFunction((n) => window.studio.timings.length > n, { timeout: 60000 }, n);
    out.steps.edit = await page.evaluate(() => window.studio.timings.at(-1));
    out.steps.previewChanged = (await digest('save_preview')) !== previewBefore;
    await page.waitForSelector('#panel input[name="depth_mm"]');
    out.steps.depthAfter = await page.$eval('#panel input[name="depth_mm"]', (e) => e.value);
    if (shots) await (await page.$('#panel')).screenshot({ path: `${shots}/studio_panel.png` });

    // 2. A bad value shows the located error beside its control, and nothing is written.
    await page.click('#panel input[name="depth_mm"]', { clickCount: 3 });
    await page.keyboard.type('-3');
    await page.keyboard.press('Tab');
    await page.waitForFunction(() => document.querySelector('#panel .param-error[data-param="depth_mm"]')?.textContent, { timeout: 20000 });
    out.steps.badValueError = await page.$eval('#panel .param-error[data-param="depth_mm"]', (e) => e.textContent);

    // 3. Cues: drag on a stroke places a slope cue, it is moved, a click places a curvature
    //    cue, and both are deleted again.
    const cues = () => page.evaluate(async () => (await (await fetch('/api/cues?node=inflation')).json()).cues);
    const at = (x, y) => page.evaluate((x, y) => {
      const r = document.querySelector('#cue-editor img').getBoundingClientRect();
      const img = document.querySelector('#cue-editor img');
      return { x: r.left + ((x + 0.5) * r.width) / img.naturalWidth, y: r.top + ((y + 0.5) * r.height) / img.naturalHeight };
    }, x, y);
    const drag = async (a, b) => {
      const p = await at(...a), q = await at(...b);
      await page.mouse.move(p.x, p.y);
      await page.mouse.down();
      for (let i = 1; i <= 6; i++) await page.mouse.move(p.x + ((q.x - p.x) * i) / 6, p.y + ((q.y - p.y) * i) / 6);
      await page.mouse.up();
    };
    const rerun = async (what) => {
      const k = await timings();
      await what();
      await page.waitForFunction((k) => window.studio.timings.length > k, { timeout: 60000 }, k);
      return page.evaluate(() => window.studio.timings.at(-1));
    };
    out.steps.cuesBefore = await cues();
    const heightBefore = await digest('heightmap');
    const loadsBefore = await page.evaluate(() => window.studio.reliefLoads);
    out.steps.addSlope = await rerun(() => drag([sx, sy], [sx, sy - 15]));
    out.steps.cuesAdded = await cues();
    out.steps.heightChanged = (await digest('heightmap')) !== heightBefore;
    await page.waitForFunction((l) => window.studio.reliefLoads > l, { timeout: 30000 }, loadsBefore);
    out.steps.reliefReloaded = true;
    out.steps.moveSlope = await rerun(() => drag([sx, sy], [sx + 1, sy + 1]));
    out.steps.cuesMoved = await cues();
    const c = await at(cx, cy);
    out.steps.addCurvature = await rerun(async () => { await page.mouse.click(c.x, c.y); });
    out.steps.cuesCurved = await cues();
    out.steps.inflateAfterCurvature = await page.evaluate(() => window.studio.states.inflation);
    if (shots) {
      await (await page.$('#cue-view')).screenshot({ path: `${shots}/studio_cues.png` });
      await (await page.$('#relief-view')).screenshot({ path: `${shots}/studio_relief.png` });
      await page.screenshot({ path: `${shots}/studio_page.png` });
    }
    // Delete the curvature cue (selected: it was just placed) with the button, the slope cue
    // with the Delete key after clicking it.
    out.steps.deleteCurvature = await rerun(() => page.click('#cue-delete'));
    const s = await at(sx + 1, sy + 1);
    out.steps.deleteSlope = await rerun(async () => {
      await page.mouse.click(s.x, s.y);
      await page.keyboard.press('Delete');
    });
    out.steps.cuesAfter = await cues();
    out.steps.inflateFinal = await page.evaluate(() => window.studio.states.inflation);
    out.timings = await page.evaluate(() => window.studio.timings);
  } catch (e) {
    // Say what the page was doing when a step failed: which of the first load's conditions
    // held, the status line, the relief view's message.
    out.stateAtError = await Promise.race([
      pageRef.evaluate(() => ({
        studio: window.studio ? { ready: window.studio.ready, reliefLoads: window.studio.reliefLoads,
          webgl: window.studio.webgl, passes: window.studio.passes, timings: window.studio.timings.length } : null,
        status: document.querySelector('#status')?.textContent,
        reliefFile: document.querySelector('#relief-file')?.textContent,
        cueImg: document.querySelector('#cue-editor img')?.naturalWidth ?? null,
        gallery: [...document.querySelectorAll('#gallery img')].map((i) => [i.src.split('?')[0].slice(-40), i.complete, i.naturalWidth]),
      })).catch((err) => `cannot read the page: ${err}`),
      new Promise((r) => setTimeout(() => r('the page did not answer within 10 s'), 10000)),
    ]);
    out.inFlightAtError = [...inFlight].map(([r, t]) => `${r.method()} ${r.url().replace(/token=[0-9a-f]+/, 'token=…')} since ${t} ms`);
    throw e;
  } finally {
    await browser.close();
  }
}

main().then(
  () => { console.log('RESULT ' + JSON.stringify(out)); },
  (e) => { out.error = String(e && e.stack || e); console.log('RESULT ' + JSON.stringify(out)); process.exitCode = 1; },
);
