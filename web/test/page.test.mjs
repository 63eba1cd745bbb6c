// The web page in headless Chromium (Debian's), tried as a user would: it
// opens on the demo with the image `phong demo` writes, turns under a drag,
// changes when a term is toggled, explains a clicked pixel, downloads the
// image shown, opens a dropped or picked model, and names a bad file in one
// line. Run by scripts/web-test.sh, which serves the page and passes:
//   PHONG_URL      the page's address
//   PHONG_SHA256   SHA-256 of `phong demo --width 640 --height 360`'s PNG
//   PHONG_FILES    a folder with cube.obj, broken.obj and huge.obj (sparse, 2 GiB)
//   PHONG_BIN      the phong program, to render a downloaded scene file
import { chromium } from "playwright-core";
import { createHash } from "node:crypto";
import { readFileSync, writeFileSync } from "node:fs";
import { execFileSync } from "node:child_process";
import assert from "node:assert/strict";

const url = process.env.PHONG_URL;
const files = process.env.PHONG_FILES;
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  args: ["--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"],
});
let failed = 0;

async function test(name, body) {
  const context = await browser.newContext({ viewport: { width: 1400, height: 850 }, acceptDownloads: true });
  const page = await context.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(e.message));
  try {
    await body(page);
    assert.deepEqual(errors, [], "no script errors");
    console.log(`ok   ${name}`);
  } catch (e) {
    failed++;
    console.log(`FAIL ${name}: ${e.message}`);
  }
  await context.close();
}

const attr = (page, name) => page.evaluate((n) => document.body.getAttribute(n), name);
const ready = (page) => page.waitForSelector('body[data-phong-ready="1"]', { timeout: 60000 });
// waits until `name` differs from `old` (a new image, a new message)
async function changed(page, name, old) {
  await page.waitForFunction(([n, o]) => {
    const v = document.body.getAttribute(n);
    return v !== null && v !== o;
  }, [name, old], { timeout: 30000 });
  return attr(page, name);
}

// the egui image: the central panel's picture, centred in the canvas
async function imageCentre(page) {
  const box = await (await page.$("#phong")).boundingBox();
  return { x: box.x + 633, y: box.y + 398 };
}

await test("the demo page shows the image phong demo writes", async (page) => {
  await page.goto(`${url}/?scene=demo&width=640&height=360`);
  await ready(page);
  assert.equal(await attr(page, "data-phong-size"), "640x360");
  assert.equal(await attr(page, "data-phong-sha256"), process.env.PHONG_SHA256);
});

await test("a drag turns the model, a term toggled changes the image, a click explains a pixel", async (page) => {
  await page.goto(`${url}/?scene=demo&width=640&height=360`);
  await ready(page);
  const first = await attr(page, "data-phong-sha256");
  const c = await imageCentre(page);
  await page.mouse.move(c.x, c.y);
  await page.mouse.down();
  for (let i = 1; i <= 10; i++) await page.mouse.move(c.x + 6 * i, c.y);
  await page.mouse.up();
  const turned = await changed(page, "data-phong-sha256", first);
  // the specular checkbox, in the left panel ("specular  max(r·v, 0)^sh …")
  const box = await (await page.$("#phong")).boundingBox();
  await page.mouse.click(box.x + 15, box.y + 114);
  await changed(page, "data-phong-sha256", turned);
  await page.mouse.click(c.x, c.y);
  const explained = await changed(page, "data-phong-explained", null);
  assert.match(explained, /^\d+,\d+:\d+,\d+,\d+$/);
});

await test("Save image downloads the PNG shown", async (page) => {
  await page.goto(`${url}/?scene=demo&width=640&height=360`);
  await ready(page);
  const box = await (await page.$("#phong")).boundingBox();
  const download = page.waitForEvent("download");
  await page.mouse.click(box.x + 124, box.y + 12); // "Save image…"
  const d = await download;
  const bytes = readFileSync(await d.path());
  assert.equal(d.suggestedFilename(), "phong.png");
  assert.equal(createHash("sha256").update(bytes).digest("hex"), process.env.PHONG_SHA256);
});

await test("a picked model opens; a bad one and a 2 GiB one give one-line errors", async (page) => {
  await page.goto(`${url}/?scene=demo&width=640&height=360`);
  await ready(page);
  const demo = await attr(page, "data-phong-sha256");
  await page.setInputFiles("#phong-file", `${files}/cube.obj`);
  assert.equal(await changed(page, "data-phong-message", null), "opened cube.obj");
  await changed(page, "data-phong-sha256", demo);
  await page.setInputFiles("#phong-file", `${files}/broken.obj`);
  const error = await changed(page, "data-phong-error", null);
  assert.match(error, /^broken\.obj:2: face index 2 is out of range/);
  assert.ok(!error.includes("\n"));
  await page.setInputFiles("#phong-file", `${files}/huge.obj`);
  const huge = await changed(page, "data-phong-error", error);
  assert.match(huge, /huge\.obj: 2147483648 bytes: expected at most/);
});

await test("Save scene downloads a scene file that phong render turns into the image shown", async (page) => {
  await page.goto(`${url}/?scene=demo&width=640&height=360`);
  await ready(page);
  const demo = await attr(page, "data-phong-sha256");
  await page.setInputFiles("#phong-file", `${files}/cube.obj`);
  await changed(page, "data-phong-sha256", demo);
  const shown = await attr(page, "data-phong-sha256");
  const box = await (await page.$("#phong")).boundingBox();
  const download = page.waitForEvent("download", { timeout: 10000 });
  await page.mouse.click(box.x + 222, box.y + 12); // "Save scene…"
  const d = await download.catch(async (e) => {
    throw new Error(`${e.message}; the viewer says: ${await attr(page, "data-phong-message")}`);
  });
  assert.equal(d.suggestedFilename(), "phong-view.toml");
  const scene = `${files}/saved.toml`;
  writeFileSync(scene, readFileSync(await d.path()));
  const png = `${files}/saved.png`;
  execFileSync(process.env.PHONG_BIN, ["render", scene, "-o", png]);
  assert.equal(createHash("sha256").update(readFileSync(png)).digest("hex"), shown);
});

await test("a model dropped on the page opens", async (page) => {
  await page.goto(`${url}/?scene=demo&width=640&height=360`);
  await ready(page);
  const text = readFileSync(`${files}/cube.obj`, "utf8");
  const transfer = await page.evaluateHandle((t) => {
    const dt = new DataTransfer();
    dt.items.add(new File([t], "dropped-cube.obj"));
    return dt;
  }, text);
  await page.dispatchEvent("#phong", "drop", { dataTransfer: transfer });
  assert.equal(await changed(page, "data-phong-message", null), "opened dropped-cube.obj");
});

await browser.close();
if (failed) {
  console.log(`web-test: ${failed} failed`);
  process.exit(1);
}
console.log("web-test: all passed");
