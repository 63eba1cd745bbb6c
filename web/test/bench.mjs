// ms per frame on the web page in headless Chromium, for the demo and the
// bunny at 1280×720 (the page's own bench: the View's frames, median of
// 20, one thread), for each served page given, ROUNDS times:
//   node bench.mjs ROUNDS [--native BIN] URL...
// Each round runs the pages in turn, their order rotated from round to
// round (a page run later in a round drew 4–6 % slower in one run), then,
// with --native, the same frames natively (`BIN bench SCENE --size
// 1280x720 --threads 1 --interaction material`, the View's frames with
// the geometry kept), so that each page / native ratio is taken within
// one round: this machine's speed moves by 20–50 % within minutes, and
// the ratio of two medians taken minutes apart moves with it. Prints
// each round, then for each page the medians and the median of the
// per-round ratios (to native, and to the first page).
// (scripts/web-test.sh --bench runs it on the page it built. To compare
// builds, serve each one's web/dist by `python3 web/test/serve.py DIST
// PORT`: cross-origin isolated, so that the page's clock counts in 5 µs
// steps, not 100 µs.)
import { execFileSync } from "node:child_process";
import { existsSync } from "node:fs";
import { launchQuiet } from "./quiet.mjs";

const args = process.argv.slice(2);
const rounds = Number(args.shift());
let native = null;
if (args[0] === "--native") {
  args.shift();
  native = args.shift();
}
const urls = args;
if (!(rounds > 0) || urls.length === 0) {
  console.error("usage: node bench.mjs ROUNDS [--native BIN] URL...");
  process.exit(2);
}
// the bunny natively: where the page's sample is, in the shared assets
const bunnyScene = process.env.PHONG_BUNNY ?? new URL("../../../shared/assets/StanfordBunny/StanfordBunny.toml", import.meta.url).pathname;
// (the bunny only where the shared assets are: the page's samples come from there too)
const scenes = [
  ["demo", "scene=demo&width=1280&height=720&bench=20", 'body[data-phong-ready="1"][data-phong-ms]', "demo"],
  [
    "bunny",
    "url=samples/StanfordBunny/StanfordBunny.toml&with=stanford-bunny.obj&bench=20",
    'body[data-phong-size="1280x720"][data-phong-message^="opened"][data-phong-ms]',
    bunnyScene,
  ],
].filter(([name]) => name === "demo" || existsSync(bunnyScene));

function nativeMs(scene) {
  const out = execFileSync(native, ["bench", scene, "--size", "1280x720", "--threads", "1", "--frames", "60", "--interaction", "material"], {
    encoding: "utf8",
  });
  const m = out.match(/median=([0-9.]+)/);
  if (!m) throw new Error(`bench.mjs: no median in ${native}'s output: ${out}`);
  return Number(m[1]);
}

const median = (xs) => {
  const s = [...xs].sort((a, b) => a - b);
  const h = s.length >> 1;
  return s.length % 2 ? s[h] : (s[h - 1] + s[h]) / 2;
};

// times[key][name]: one value per round
const times = {};
const record = (key, name, ms) => ((times[key] ??= {})[name] ??= []).push(ms);
const browser = await launchQuiet();
for (let r = 0; r < rounds; r++) {
  const order = [...urls.slice(r % urls.length), ...urls.slice(0, r % urls.length)];
  for (const url of order) {
    const page = await browser.newPage({ viewport: { width: 1400, height: 850 } });
    const ms = [];
    for (const [name, query, done] of scenes) {
      await page.goto(`${url}/?${query}`);
      await page.waitForSelector(done, { timeout: 120000 });
      const v = Number(await page.getAttribute("body", "data-phong-ms"));
      record(url, name, v);
      ms.push(v);
    }
    console.log(`round ${r + 1} ${url}: ${scenes.map(([name], i) => `${name} ${ms[i]} ms`).join(", ")}`);
    await page.close();
  }
  if (native) {
    const ms = scenes.map(([name, , , scene]) => {
      const v = nativeMs(scene);
      record("native", name, v);
      return v;
    });
    console.log(`round ${r + 1} native: ${scenes.map(([name], i) => `${name} ${ms[i]} ms`).join(", ")}`);
  }
}
await browser.close();

const ratio = (a, b, name) => median(times[a][name].map((x, i) => x / times[b][name][i])).toFixed(3);
for (const url of urls) {
  for (const [name] of scenes) {
    let line = `${url} ${name}: median ${median(times[url][name]).toFixed(2)} ms`;
    if (native) line += `, native ${median(times.native[name]).toFixed(2)} ms, page / native per round: median ${ratio(url, "native", name)}`;
    if (url !== urls[0]) line += `, / ${urls[0]} per round: median ${ratio(url, urls[0], name)}`;
    console.log(line);
  }
}
