// Opens a sweep report (a file:// URL) in headless Chromium over the DevTools protocol
// (puppeteer-core with the system's Chromium), for tests/sweep_report.rs. Usage:
//   PUPPETEER_CORE=<dir of puppeteer-core> CHROMIUM=<binary> node check.cjs URL SCREENSHOT.png
// Prints one JSON line `RESULT {...}`: console errors and warnings, page errors, failed
// requests, images that did not load, table rows and plots, and whether a click on a column
// header sorted the table.
'use strict';
const puppeteer = require(process.env.PUPPETEER_CORE);

const url = process.argv[2];
const shot = process.argv[3];
const out = { console: [], pageErrors: [], failedRequests: [], brokenImages: [], images: 0 };

async function main() {
  const browser = await puppeteer.launch({
    executablePath: process.env.CHROMIUM,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage', '--no-first-run',
      '--allow-file-access-from-files'],
    defaultViewport: { width: 1400, height: 1000 },
  });
  try {
    const page = await browser.newPage();
    page.on('console', (m) => {
      if (m.type() === 'error' || m.type() === 'warn' || m.type() === 'warning') out.console.push(`${m.type()}: ${m.text()}`);
    });
    page.on('pageerror', (e) => out.pageErrors.push(e.message));
    page.on('requestfailed', (r) => out.failedRequests.push(`${r.url()} ${r.failure()?.errorText}`));
    await page.goto(url, { waitUntil: 'load' });
    // Lazy images below the fold: scroll through the page so every one is fetched.
    await page.evaluate(async () => {
      for (const img of document.querySelectorAll('img')) img.loading = 'eager';
      await Promise.all([...document.images].map((i) => i.complete ? null : new Promise((r) => { i.onload = r; i.onerror = r; })));
    });
    const imgs = await page.$$eval('img', (is) => is.map((i) => ({ src: i.getAttribute('src'), ok: i.complete && i.naturalWidth > 0 })));
    out.images = imgs.length;
    out.brokenImages = imgs.filter((i) => !i.ok).map((i) => i.src);
    out.rows = await page.$$eval('#results tbody tr', (rs) => rs.length);
    out.plots = await page.$$eval('figure img', (is) => is.length);
    out.graphs = await page.$$eval('table.summary tbody tr td:first-child', (ts) => ts.map((t) => t.textContent));
    await page.screenshot({ path: shot, fullPage: false });
    // Sorting: click the `graph` column, then check the column is in order.
    await page.click('#results th[data-col="1"]');
    out.sorted = await page.$$eval('#results tbody tr td:nth-child(2)', (ts) => {
      const v = ts.map((t) => t.textContent);
      return v.every((x, i) => i === 0 || v[i - 1].localeCompare(x) <= 0);
    });
  } finally {
    await browser.close();
  }
  console.log('RESULT ' + JSON.stringify(out));
}

main().catch((e) => { console.log('RESULT ' + JSON.stringify({ fatal: String(e && e.stack || e) })); process.exit(1); });
