// Opens the dashboard in chromium and counts requestAnimationFrame callbacks over SECONDS.
//   node fps.mjs URL CHROMIUM SECONDS   -> "loaded" once the page plots, then SECONDS later
//                                          "fps 58.3 over 20 s, 64 variants plotted, 41234 points"
import { chromium } from "playwright-core";
const [url, exe, seconds] = process.argv.slice(2);
const browser = await chromium.launch({ executablePath: exe, args: ["--no-sandbox"] });
const page = await browser.newPage({ viewport: { width: 1600, height: 1200 } });
await page.goto(url);
await page.waitForFunction(() => Object.keys(window.derivlabDashboard.plotted()).length > 0, null, { timeout: 90000 });
console.log("loaded");  // dashboard.sh starts its CPU window after this line
const f0 = await page.evaluate(() => window.derivlabDashboard.frames());
const t0 = Date.now();
await page.waitForTimeout(Number(seconds) * 1000);
const f1 = await page.evaluate(() => window.derivlabDashboard.frames());
const dt = (Date.now() - t0) / 1000;
const plotted = await page.evaluate(() => window.derivlabDashboard.plotted());
const points = Object.values(plotted).reduce((a, b) => a + b, 0);
console.log(`fps ${((f1 - f0) / dt).toFixed(1)} over ${dt.toFixed(0)} s, ${Object.keys(plotted).length} variants plotted, ${points} points received`);
await browser.close();
