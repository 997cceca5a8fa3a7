// Drives the live dashboard of a running Chen A/B lab with chromium (playwright-core).
//   node dashboard.test.mjs --url URL --token-file FILE --chromium PATH --out DIR
// No timing asserts: every wait is for a condition, with generous limits for a loaded machine.
import { chromium } from "playwright-core";
import fs from "node:fs";
import path from "node:path";

const arg = (name) => {
  const i = process.argv.indexOf(`--${name}`);
  if (i < 0 || i + 1 >= process.argv.length) throw new Error(`missing --${name}`);
  return process.argv[i + 1];
};
const url = arg("url"), tokenFile = arg("token-file"), exe = arg("chromium"), out = arg("out");
const LONG = 120_000;
let passed = 0, failed = 0;
function check(ok, what) {
  if (ok) { passed++; console.log(`ok   ${what}`); } else { failed++; console.log(`FAIL ${what}`); }
}
async function until(what, fn, timeoutMs = LONG) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const v = await fn().catch(() => undefined);
    if (v) return v;
    if (Date.now() > end) throw new Error(`timed out waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 250));
  }
}

const token = (await until("the token file " + tokenFile, async () =>
  fs.existsSync(tokenFile) && fs.readFileSync(tokenFile, "utf8").trim())).toString();
const post = (body, headers = {}) =>
  fetch(new URL("api/variants", url), { method: "POST", headers: { "Content-Type": "application/json", ...headers },
                                         body: typeof body === "string" ? body : JSON.stringify(body) });
const state = async () => (await fetch(new URL("api/state", url))).json();
const orderOf = async (id) => (await state()).variants.find((v) => v.id === id)?.order;

const browser = await chromium.launch({ executablePath: exe, args: ["--no-sandbox", "--disable-gpu"] });
const errors = [];
try {
  const page = await browser.newPage({ viewport: { width: 1600, height: 1300 } });
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(String(e)));
  page.on("dialog", (d) => { errors.push("a dialog opened: " + d.message()); d.dismiss(); });
  await page.goto(`${url}#token=${token}`);
  page.setDefaultTimeout(LONG);

  // Both variants in the table, with their predicted and measured delays.
  await page.waitForFunction(() => {
    const ids = window.derivlabDashboard.variants().map((v) => v.id);
    return ids.includes("m1") && ids.includes("m2");
  }, null, { timeout: LONG, polling: 250 });
  const delays = {};
  for (const id of ["m1", "m2"]) {
    const row = page.locator(`#variants tr[data-variant="${id}"]`);
    await until(`a measured delay for ${id}`, async () =>
      !["", "–"].includes((await row.locator(".delay-measured").textContent()).trim()));
    const pred = (await row.locator(".delay-predicted").textContent()).trim();
    const meas = (await row.locator(".delay-measured").textContent()).trim();
    check(Number.isFinite(Number(pred)) && Number.isFinite(Number(meas)),
          `table row ${id}: predicted delay ${pred} ms, measured ${meas} ms`);
    delays[id] = Number(pred);
  }
  // M = j lags by half its window; M = j + 1 has no predicted delay (the paper, Section III).
  check(delays.m1 > delays.m2, `table: m1 (M = 1) predicts more delay than m2 (M = 2): ${delays.m1} > ${delays.m2} ms`);
  check(errors.length === 0, `the page loaded with no console error (${errors.join(" | ")})`);
  const m1Order = Number((await page.locator('#variants tr[data-variant="m1"] .order').textContent()).trim());
  check(m1Order === 1, `table: m1 has M = ${m1Order} at the start`);

  // The plots keep receiving points for both variants.
  const first = await page.evaluate(() => window.derivlabDashboard.plotted());
  await page.waitForFunction((a) => {
    const b = window.derivlabDashboard.plotted();
    return b.m1 > (a.m1 || 0) && b.m2 > (a.m2 || 0);
  }, first, { timeout: LONG, polling: 250 });
  const second = await page.evaluate(() => window.derivlabDashboard.plotted());
  check(second.m1 > (first.m1 || 0) && second.m2 > (first.m2 || 0),
        `plotted points rise: m1 ${first.m1} -> ${second.m1}, m2 ${first.m2} -> ${second.m2}`);

  // Change m1's order from the page's form.
  const form = page.locator("#control");
  await form.locator('select[name="action"]').selectOption("change");
  await form.locator('input[name="id"]').fill("m1");
  await form.locator('input[name="order"]').fill("2");
  await form.locator('button[type="submit"]').click();
  await page.waitForSelector("#control-reply.ok, #control-reply.bad", { timeout: LONG });
  const reply = (await page.locator("#control-reply").textContent()).trim();
  check((await page.locator("#control-reply.ok").count()) === 1, `order change confirmed: ${reply}`);
  await until("the table showing M = 2 for m1", async () =>
    (await page.locator('#variants tr[data-variant="m1"] .order').textContent()).trim() === "2");
  check(true, "table: m1 has M = 2 after the change");
  check((await orderOf("m1")) === 2, "the monitor's state: m1 estimates come with order 2");

  // A refused value changes nothing and the page shows why.
  await form.locator('input[name="order"]').fill("9");
  await form.locator('button[type="submit"]').click();
  await until("the refusal of order 9", async () =>
    (await page.locator("#control-reply.bad").count()) === 1 &&
    (await page.locator("#control-reply").textContent()).includes("order 9"));
  check(true, `order 9 refused: ${(await page.locator("#control-reply").textContent()).trim()}`);
  // One the estimator itself refuses (a window that is no whole number of samples).
  await form.locator('input[name="order"]').fill("");
  await form.locator('input[name="window_s"]').fill("0.0505");
  await form.locator('button[type="submit"]').click();
  await until("the estimator's refusal", async () =>
    (await page.locator("#control-reply.bad").count()) === 1 &&
    (await page.locator("#control-reply").textContent()).includes("refused variant m1"), LONG);
  check(true, `window 0.0505 refused: ${(await page.locator("#control-reply").textContent()).trim()}`);
  await form.locator('input[name="window_s"]').fill("");
  check((await orderOf("m1")) === 2, "after the refusals m1 still has order 2");

  // The API without the page.
  let r = await post({ id: "m1", order: 1 });
  check(r.status === 403, `POST without the token: HTTP ${r.status}`);
  r = await post({ id: "m1", order: 1 }, { "X-Derivlab-Token": "0".repeat(token.length) });
  check(r.status === 403, `POST with a wrong token: HTTP ${r.status}`);
  r = await post('{"id": "m1", "order": "two"}', { "X-Derivlab-Token": token });
  const bad = await r.json();
  check(r.status === 400 && bad.message.includes('"order"'), `POST with a bad field: HTTP ${r.status}: ${bad.message}`);
  r = await post("{not json", { "X-Derivlab-Token": token });
  check(r.status === 400, `POST with bad JSON: HTTP ${r.status}`);
  check((await orderOf("m1")) === 2, "after the refused POSTs m1 still has order 2");

  // A variant id that looks like HTML is shown as text.
  const evil = "<img src=x onerror=alert(1)>";
  r = await post({ add: true, id: evil, estimator: "est-m2", channel: "x1", deriv: 1, order: 2, window_s: 0.05 },
                 { "X-Derivlab-Token": token });
  check(r.status === 200, `adding the variant ${evil}: HTTP ${r.status}: ${(await r.json()).message}`);
  await until("the HTML-like id in the table", async () =>
    (await page.locator("#variants td.id").allTextContents()).includes(evil));
  check((await page.locator("img").count()) === 0, "no <img> element in the page: the id is text");

  // The refused requests above are logged by the browser as failed loads with their status;
  // anything else is an error of the page.
  const unexpected = errors.filter((e) => !/status of (400|409) /.test(e));
  check(unexpected.length === 0, `no other console error (${unexpected.join(" | ")})`);
  await page.screenshot({ path: path.join(out, "dashboard.png"), fullPage: true });
  console.log(`screenshot: ${path.join(out, "dashboard.png")}`);
} catch (e) {
  failed++;
  console.log(`FAIL ${e.message}`);
  if (errors.length) console.log(`console errors: ${errors.join(" | ")}`);
} finally {
  await browser.close();
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
