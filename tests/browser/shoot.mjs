// Screenshots of a run report for the docs: the 3D view at chosen views, the plots, the top of the
// iterations table (headless Chromium, as check.mjs opens it).
//
//   node shoot.mjs REPORT.html OUT_PREFIX --views 5,40 [--rows 18]
// writes OUT_PREFIX-view-5.png, OUT_PREFIX-view-40.png, OUT_PREFIX-plots.png, OUT_PREFIX-iterations.png
import { chromium } from 'playwright-core';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const args = process.argv.slice(2);
const option = (name, fallback) => {
  const i = args.indexOf(name);
  if (i < 0) return fallback;
  const v = args[i + 1];
  args.splice(i, 2);
  return v;
};
const views = option('--views', '').split(',').filter(Boolean).map(Number);
const rows = Number(option('--rows', '18'));
const layersOn = option('--show', '').split(',').filter(Boolean);
if (args.length !== 2) {
  console.error('usage: node shoot.mjs REPORT.html OUT_PREFIX --views 5,40 [--rows 18] [--show unknown]');
  process.exit(2);
}
const [report, prefix] = args;
const browser = await chromium.launch({
  executablePath: process.env.VANTAGE_CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--use-gl=angle', '--enable-unsafe-swiftshader',
    '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
try {
  const page = await browser.newPage({ viewport: { width: 1200, height: 900 } });
  await page.goto(pathToFileURL(path.resolve(report)).href, { waitUntil: 'load', timeout: 120000 });
  await page.waitForFunction(() => document.getElementById('view3d')?.dataset.drawn === 'true', null, { timeout: 60000 });
  for (const name of layersOn) await page.evaluate((n) => window.vantageView.show(n, true), name);
  for (const v of views) {
    await page.evaluate((k) => window.vantageView.choose(k), v);
    await page.locator('#view3d').screenshot({ path: `${prefix}-view-${v}.png` });
    console.log(`${prefix}-view-${v}.png`);
  }
  await page.locator('#plots').screenshot({ path: `${prefix}-plots.png` });
  console.log(`${prefix}-plots.png`);
  // The table's first rows (a screen of them, not all).
  await page.evaluate((n) => {
    document.querySelectorAll('table.iterations tr').forEach((tr, i) => { if (i > n) tr.style.display = 'none'; });
  }, rows);
  await page.locator('#iterations').screenshot({ path: `${prefix}-iterations.png` });
  console.log(`${prefix}-iterations.png`);
} finally {
  await browser.close();
}
