// ms per frame on the web page in headless Chromium, for the demo and the
// bunny at 1280×720 (the page's own bench: the View's frames, median of
// 20, one thread), for each served page given, in turn, ROUNDS times:
//   node bench.mjs ROUNDS URL...
// (scripts/web-test.sh --bench runs the same through page.test.mjs; this
// compares builds, e.g. two commits' web/dist served side by side, each
// by `python3 web/test/serve.py DIST PORT`: cross-origin isolated, so that
// the page's clock counts in 5 µs steps, not 100 µs.)
import { launchQuiet } from "./quiet.mjs";

const [rounds, ...urls] = process.argv.slice(2);
const browser = await launchQuiet();
const bunny = "url=samples/StanfordBunny/StanfordBunny.toml&with=stanford-bunny.obj";
for (let r = 0; r < Number(rounds); r++) {
  for (const url of urls) {
    const page = await browser.newPage({ viewport: { width: 1400, height: 850 } });
    const ms = [];
    for (const [query, done] of [
      ["scene=demo&width=1280&height=720&bench=20", 'body[data-phong-ready="1"][data-phong-ms]'],
      [`${bunny}&bench=20`, 'body[data-phong-size="1280x720"][data-phong-message^="opened"][data-phong-ms]'],
    ]) {
      await page.goto(`${url}/?${query}`);
      await page.waitForSelector(done, { timeout: 120000 });
      ms.push(await page.getAttribute("body", "data-phong-ms"));
    }
    console.log(`${url}: demo ${ms[0]} ms, bunny ${ms[1]} ms`);
    await page.close();
  }
}
await browser.close();
