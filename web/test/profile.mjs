// Runs the page's bench in headless Chromium with V8 writing its code's
// symbols for `perf` (--perf-prof), to profile the page's wasm as compiled:
//   perf record -k mono -o page.data node web/test/profile.mjs N URL demo|bunny
//   perf inject --jit -i page.data -o page.jit.data && perf report -i page.jit.data --sort sym
// (URL a served web/dist; N frames; V8's jit-*.dump files land in the
// working folder.)
import { launchQuiet } from "./quiet.mjs";

const [frames, url, scene] = process.argv.slice(2);
const browser = await launchQuiet(["--js-flags=--perf-prof --no-wasm-lazy-compilation"]);
const page = await browser.newPage({ viewport: { width: 1400, height: 850 } });
const [query, done] =
  scene === "demo"
    ? [`scene=demo&width=1280&height=720&bench=${frames}`, 'body[data-phong-ready="1"][data-phong-ms]']
    : [
        `url=samples/StanfordBunny/StanfordBunny.toml&with=stanford-bunny.obj&bench=${frames}`,
        'body[data-phong-size="1280x720"][data-phong-message^="opened"][data-phong-ms]',
      ];
await page.goto(`${url}/?${query}`);
await page.waitForSelector(done, { timeout: 120000 });
console.log(`${scene}: ${await page.getAttribute("body", "data-phong-ms")} ms a frame (median of ${frames})`);
await browser.close();
