// Debian's Chromium for timing the page: headless, without a GPU process
// (SwiftShader, which the page tests draw with, would share the cores with
// the bench) and without its background services. `extra`: more flags.
import { chromium } from "playwright-core";

export function launchQuiet(extra = []) {
  return chromium.launch({
    executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
    args: ["--no-sandbox", "--disable-gpu", ...extra, "--disable-background-networking", "--disable-component-update", "--disable-sync"],
  });
}
