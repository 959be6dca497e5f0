// Open a URL in an installed headless chromium (no browser download), wait until the rerun web
// viewer has drawn content in every listed screen region, save a PNG screenshot and print one JSON
// line describing what was seen. Used by tests/test_dashboard_browser.py.
//
//   node screenshot.mjs --url URL --out FILE.png --browser /usr/bin/chromium --regions REGIONS.json
//                       [--width 1600] [--height 1000] [--timeout-ms 45000] [--poll-ms 1000]
//
// REGIONS.json: [{"name": ..., "x0": 0.1, "x1": 0.3, "y0": 0.2, "y1": 0.5,   (fractions of the page)
//                 "metric": "chroma" | "dark" | "color", "rgb": [r, g, b] (color only), "min": 0.004}, ...]
// "chroma": fraction of pixels whose max(r, g, b) - min(r, g, b) > 30 (coloured lines, tinted robots);
// "dark": fraction of pixels with max(r, g, b) < 90 (text); "color": fraction of pixels within 40
// of `rgb` in every channel (one case's curves). Regions may repeat a box. A region is ready when its fraction
// reaches "min". The page is polled (one screenshot each time) until every region is ready or the
// timeout; the last screenshot is saved either way.
//
// Output: {"ok": true, "ready": bool, "seconds": s, "canvas_seconds": s (the app's canvas appeared),
// "ready_at": {name: s (first had content)}, "regions": {name: fraction}, "webgl2": bool,
// "console": [warnings and errors of the page]}; exit 0. On a failure to launch or load:
// {"ok": false, "error": ...}, exit 1.
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import puppeteer from "puppeteer-core";

function options(argv) {
  const out = { width: 1600, height: 1000, "timeout-ms": 45000, "poll-ms": 1000 };
  for (let i = 2; i < argv.length; i += 2) out[argv[i].replace(/^--/, "")] = argv[i + 1];
  for (const key of ["url", "out", "browser", "regions"]) {
    if (!out[key]) throw new Error(`missing --${key}`);
  }
  return out;
}

// Fractions of the listed regions in a PNG, measured by the page itself (canvas 2D decode).
async function measure(page, png, regions) {
  return page.evaluate(async (b64, regions) => {
    const blob = await (await fetch(`data:image/png;base64,${b64}`)).blob();
    const image = await createImageBitmap(blob);
    const canvas = new OffscreenCanvas(image.width, image.height);
    const ctx = canvas.getContext("2d");
    ctx.drawImage(image, 0, 0);
    const result = {};
    for (const r of regions) {
      const x = Math.round(r.x0 * image.width), y = Math.round(r.y0 * image.height);
      const w = Math.max(1, Math.round((r.x1 - r.x0) * image.width));
      const h = Math.max(1, Math.round((r.y1 - r.y0) * image.height));
      const d = ctx.getImageData(x, y, w, h).data;
      let hits = 0;
      for (let i = 0; i < d.length; i += 4) {
        const hi = Math.max(d[i], d[i + 1], d[i + 2]), lo = Math.min(d[i], d[i + 1], d[i + 2]);
        if (r.metric === "dark" ? hi < 90
            : r.metric === "color" ? Math.max(Math.abs(d[i] - r.rgb[0]), Math.abs(d[i + 1] - r.rgb[1]),
                                              Math.abs(d[i + 2] - r.rgb[2])) < 40
            : hi - lo > 30) hits += 1;
      }
      result[r.name] = hits / (w * h);
    }
    return result;
  }, png.toString("base64"), regions);
}

const opts = options(process.argv);
const regions = JSON.parse(readFileSync(opts.regions, "utf8"));
const profile = mkdtempSync(join(tmpdir(), "motionopt-chromium-"));
const consoleLines = [];
let browser;
let code = 0;
try {
  const start = Date.now();
  browser = await puppeteer.launch({
    executablePath: opts.browser,
    headless: true,
    userDataDir: profile,
    args: [
      // rerun needs WebGL 2: SwiftShader (software) through ANGLE, allowed explicitly
      "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist",
      // a quiet browser: no calls home, no updates, a fresh profile
      "--disable-background-networking", "--disable-component-update", "--disable-sync",
      "--no-first-run", "--disable-quic", "--disable-default-apps", "--disable-extensions",
      `--window-size=${opts.width},${opts.height}`,
    ],
    defaultViewport: { width: Number(opts.width), height: Number(opts.height) },
  });
  const page = await browser.newPage();
  page.on("console", (msg) => {
    if (["warn", "error"].includes(msg.type())) consoleLines.push(`${msg.type()}: ${msg.text()}`.slice(0, 300));
  });
  page.on("pageerror", (err) => consoleLines.push(`pageerror: ${String(err)}`.slice(0, 300)));
  const timeout = Number(opts["timeout-ms"]);
  await page.goto(opts.url, { waitUntil: "load", timeout });
  await page.waitForSelector("canvas", { timeout });
  const webgl2 = await page.evaluate(() => Boolean(document.createElement("canvas").getContext("webgl2")));
  const canvasSeconds = (Date.now() - start) / 1000;
  let png, seen = {}, ready = false;
  const readyAt = {};  // region -> seconds since launch when it first had content
  for (;;) {
    png = Buffer.from(await page.screenshot());
    seen = await measure(page, png, regions);
    for (const r of regions) {
      if (seen[r.name] >= r.min && readyAt[r.name] === undefined) readyAt[r.name] = (Date.now() - start) / 1000;
    }
    ready = regions.every((r) => seen[r.name] >= r.min);
    if (ready || Date.now() - start > timeout) break;
    await new Promise((resolve) => setTimeout(resolve, Number(opts["poll-ms"])));
  }
  writeFileSync(opts.out, png);
  console.log(JSON.stringify({ ok: true, ready, seconds: (Date.now() - start) / 1000, canvas_seconds: canvasSeconds,
                               ready_at: readyAt, regions: seen, webgl2, console: consoleLines.slice(-30) }));
} catch (err) {
  console.log(JSON.stringify({ ok: false, error: String(err), console: consoleLines.slice(-30) }));
  code = 1;
} finally {
  if (browser) await browser.close();
  rmSync(profile, { recursive: true, force: true });
}
process.exit(code);
