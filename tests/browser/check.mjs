// Opens a run report (report.html) in headless Chromium (Debian's /usr/bin/chromium, driven over
// the DevTools protocol by playwright-core) as a reader would, and checks what a reader would see:
// no JavaScript error or console error, no failed request and none off the file itself (the page
// must open offline), the 3D view drawn (its canvas's screenshot is not one flat colour), and the
// page no wider than the viewport. Prints the measurements; exits 0 when every check passes.
//
//   node check.mjs REPORT.html [--screenshot FILE.png] [--page-screenshot FILE.png] [--width 1280]
//   node check.mjs --inject-error REPORT.html   # the checker itself: a page with a JavaScript error
//                                                # must be reported (exits 0 when it is)
import { chromium } from 'playwright-core';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import zlib from 'node:zlib';

const args = process.argv.slice(2);
const option = (name, fallback) => {
  const i = args.indexOf(name);
  if (i < 0) return fallback;
  const v = args[i + 1];
  args.splice(i, 2);
  return v;
};
const flag = (name) => {
  const i = args.indexOf(name);
  if (i >= 0) args.splice(i, 1);
  return i >= 0;
};
const screenshot = option('--screenshot', '');
const pageScreenshot = option('--page-screenshot', '');
const width = Number(option('--width', '1280'));
const injectError = flag('--inject-error');
const executable = process.env.VANTAGE_CHROMIUM || '/usr/bin/chromium';
if (args.length !== 1) {
  console.error('usage: node check.mjs [--inject-error] REPORT.html [--screenshot FILE.png] [--page-screenshot FILE.png]');
  process.exit(2);
}
let report = path.resolve(args[0]);
if (!fs.existsSync(report)) {
  console.error(`check.mjs: ${report}: no such file`);
  process.exit(2);
}
if (!fs.existsSync(executable)) {
  console.error(`check.mjs: ${executable}: no Chromium (deploy/install_deps.sh installs Debian's chromium)`);
  process.exit(2);
}

// A copy of the page whose first script throws: what a broken report.js would do.
const kInjected = 'vantage check: injected error';
if (injectError) {
  const html = fs.readFileSync(report, 'utf8');
  const at = html.indexOf('<body>');
  if (at < 0) {
    console.error(`check.mjs: ${report}: no <body> to inject into`);
    process.exit(2);
  }
  const copy = path.join(fs.mkdtempSync(path.join(os.tmpdir(), 'vantage-check-')), 'report_with_error.html');
  fs.writeFileSync(copy, html.slice(0, at + 6) + `<script>throw new Error('${kInjected}');</script>` + html.slice(at + 6));
  report = copy;
}

// The PNG's pixels (8-bit RGB or RGBA, not interlaced: what Chromium writes).
function decodePng(buffer) {
  let offset = 8;
  let w = 0, h = 0, channels = 0;
  const idat = [];
  while (offset < buffer.length) {
    const length = buffer.readUInt32BE(offset);
    const type = buffer.toString('ascii', offset + 4, offset + 8);
    const body = buffer.subarray(offset + 8, offset + 8 + length);
    if (type === 'IHDR') {
      w = body.readUInt32BE(0);
      h = body.readUInt32BE(4);
      if (body[8] !== 8 || body[12] !== 0) throw new Error('PNG: only 8-bit, non-interlaced images are read here');
      channels = { 2: 3, 6: 4 }[body[9]];
      if (!channels) throw new Error(`PNG: colour type ${body[9]} not read here`);
    } else if (type === 'IDAT') {
      idat.push(body);
    }
    offset += 12 + length;
  }
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = w * channels;
  const out = Buffer.alloc(h * stride);
  for (let y = 0; y < h; ++y) {
    const filter = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; ++x) {
      const a = x >= channels ? out[y * stride + x - channels] : 0;
      const b = y > 0 ? out[(y - 1) * stride + x] : 0;
      const c = x >= channels && y > 0 ? out[(y - 1) * stride + x - channels] : 0;
      let v = line[x];
      if (filter === 1) v += a;
      else if (filter === 2) v += b;
      else if (filter === 3) v += (a + b) >> 1;
      else if (filter === 4) {
        const p = a + b - c;
        const pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      out[y * stride + x] = v & 0xff;
    }
  }
  return { w, h, channels, pixels: out };
}

// How much of the image differs from its most common colour, and how many colours it has.
function variety({ w, h, channels, pixels }) {
  const counts = new Map();
  for (let i = 0; i < w * h; ++i) {
    const k = (pixels[i * channels] << 16) | (pixels[i * channels + 1] << 8) | pixels[i * channels + 2];
    counts.set(k, (counts.get(k) || 0) + 1);
  }
  const background = Math.max(...counts.values());
  return { colours: counts.size, drawn_fraction: 1 - background / (w * h) };
}

const browser = await chromium.launch({
  executablePath: executable,
  headless: true,
  // WebGL without a GPU: SwiftShader. Nothing that would reach the network.
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--use-gl=angle', '--enable-unsafe-swiftshader',
    '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update',
    '--disable-sync', '--disable-default-apps', '--disable-domain-reliability', '--no-pings'],
});
const problems = [];
const result = { report };
try {
  const context = await browser.newContext({ viewport: { width, height: 900 } });
  const page = await context.newPage();
  const errors = [];
  const failed = [];
  const offPage = [];
  // The page must need nothing but itself: any other request is refused and counted.
  await context.route((url) => !['file:', 'data:', 'blob:'].includes(url.protocol), (route) => {
    offPage.push(route.request().url());
    return route.abort();
  });
  page.on('pageerror', (e) => errors.push(`page error: ${e.message}`));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console error: ${m.text()}`); });
  page.on('requestfailed', (r) => failed.push(`${r.url().slice(0, 120)}: ${r.failure()?.errorText}`));

  const start = performance.now();
  await page.goto(pathToFileURL(report).href, { waitUntil: 'load', timeout: 120000 });
  result.load_ms = Math.round(performance.now() - start);
  const hasView = await page.evaluate(() => !!document.getElementById('vantage-view'));
  result.has_3d_view = hasView;
  if (hasView) {
    const drawn = await page.waitForFunction(() => document.getElementById('view3d')?.dataset.drawn === 'true', null,
      { timeout: 60000 }).then(() => true, () => false);
    result.first_frame_ms = Math.round(performance.now() - start);
    Object.assign(result, await page.evaluate(() => {
      const nav = performance.getEntriesByType('navigation')[0];
      return { page_dom_content_loaded_ms: Math.round(nav.domContentLoadedEventStart),
        page_load_event_ms: Math.round(nav.loadEventStart),
        view_build_ms: Math.round(window.vantageView?.build_ms ?? -1) };
    }));
    if (!drawn) problems.push('the 3D view did not draw (no data-drawn on #view3d within 60 s)');
    const canvas = page.locator('#view3d canvas');
    if (drawn && (await canvas.count()) === 1) {
      const png = await canvas.screenshot();
      if (screenshot) fs.writeFileSync(screenshot, png);
      const v = variety(decodePng(png));
      result.canvas_colours = v.colours;
      result.canvas_drawn_fraction = Number(v.drawn_fraction.toFixed(4));
      if (v.colours < 16 || v.drawn_fraction < 0.01) problems.push(`the 3D view's canvas is blank (${v.colours} colours, ` +
        `${(100 * v.drawn_fraction).toFixed(2)} % off the background)`);
    } else if (drawn) {
      problems.push('no canvas in #view3d');
    }
  } else {
    problems.push('the page has no 3D view (no #vantage-view data)');
  }
  const size = await page.evaluate(() => ({ scroll: document.documentElement.scrollWidth, inner: window.innerWidth }));
  result.scroll_width = size.scroll;
  result.viewport_width = size.inner;
  if (size.scroll > size.inner) problems.push(`the page is wider than the viewport (${size.scroll} > ${size.inner} px)`);
  if (pageScreenshot) await page.screenshot({ path: pageScreenshot, fullPage: true });
  result.bytes = fs.statSync(report).size;
  result.js_errors = errors;
  result.failed_requests = failed;
  result.off_page_requests = offPage;
  for (const e of errors) problems.push(e);
  for (const f of failed) problems.push(`failed request: ${f}`);
  for (const u of offPage) problems.push(`request off the page: ${u.slice(0, 120)}`);
} finally {
  await browser.close();
}
result.problems = problems;
console.log(JSON.stringify(result, null, 1));
if (injectError) {
  // The checker works when it reports the injected error (and the page's own script still ran).
  const caught = problems.some((p) => p.includes(kInjected));
  console.log(caught ? `check.mjs: the injected JavaScript error was reported (${problems.length} problem(s))`
    : 'check.mjs: the injected JavaScript error was NOT reported');
  process.exit(caught ? 0 : 1);
}
console.log(problems.length === 0 ? 'check.mjs: the report opens cleanly' : `check.mjs: ${problems.length} problem(s)`);
process.exit(problems.length === 0 ? 0 : 1);
