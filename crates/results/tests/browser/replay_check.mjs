// Drives a generated replay page in headless Chromium (playwright-core) and checks it against
// the run's own files: after "next round" and "end of round" the drawn agent positions equal the
// recorded trajectory's last step of that round, the shown outcome equals rounds.csv, and the
// page made no network request; every recorded position of both bodies is drawn on the canvas,
// also on a copy of the page whose player 2 ends a round far outside the arena; the wheel, Z / X,
// dragging and "fit view" zoom, pan and reset the view. Usage: node replay_check.mjs RESULTS_DIR CONDITION DYAD PAGE
import { chromium } from "playwright-core";
import fs from "node:fs";
import path from "node:path";

const [results, condition, dyadArg, page] = process.argv.slice(2);
const dyad = Number(dyadArg);
const fail = (msg) => { console.error("replay check FAILED: " + msg); process.exit(1); };

// rounds.csv: condition,dyad,round,high_at,action_1,action_2,state_1,state_2,payoff_1,payoff_2,outcome,...
const rounds = fs.readFileSync(path.join(results, "rounds.csv"), "utf8").trim().split("\n").slice(1)
  .map((l) => l.split(",")).filter((f) => f[0] === condition && Number(f[1]) === dyad)
  .map((f) => ({ round: Number(f[2]), outcome: f[10] }));
const traj = fs.readFileSync(path.join(results, "trajectories", `${condition}-dyad${dyad}.csv`), "utf8")
  .trim().split("\n").slice(2).map((l) => l.split(",").map(Number));
const lastStep = (round) => { const rows = traj.filter((r) => r[0] === round); return rows[rows.length - 1]; };

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
const ctx = await browser.newContext();
const p = await ctx.newPage();
const url = "file://" + path.resolve(page);
const requests = [];
p.on("request", (r) => { if (r.url() !== url) requests.push(r.url()); });
const errors = [];
p.on("pageerror", (e) => errors.push(String(e)));
await p.goto(url);

async function check(round, how) {
  const s = await p.evaluate(() => ({ drawn: window.crl.lastDrawn, outcome: document.getElementById("outcome").dataset.outcome }));
  const want = lastStep(round);
  if (!want) fail(`no trajectory rows for round ${round}`);
  if (s.drawn.round !== round) fail(`${how}: page shows round ${s.drawn.round}, expected ${round}`);
  if (s.drawn.step !== want[1]) fail(`${how}: page at step ${s.drawn.step}, the round ends at step ${want[1]}`);
  for (let a = 0; a < 2; a++) {
    const [x, y] = s.drawn.agents[a].world;
    const [wx, wy] = [want[2 + 4 * a], want[3 + 4 * a]];
    if (Math.abs(x - wx) > 1e-4 || Math.abs(y - wy) > 1e-4) fail(`${how}: agent ${a + 1} drawn at (${x}, ${y}), recorded (${wx}, ${wy})`);
    const [px, py] = await p.evaluate(([x, y]) => window.crl.px(x, y), [wx, wy]);
    const [dx, dy] = s.drawn.agents[a].pixel;
    if (Math.abs(px - dx) > 0.01 || Math.abs(py - dy) > 0.01) fail(`${how}: agent ${a + 1} drawn at pixel (${dx}, ${dy}), expected (${px}, ${py})`);
  }
  const expect = rounds.find((r) => r.round === round).outcome;
  if (s.outcome !== expect) fail(`${how}: shown outcome ${s.outcome}, rounds.csv says ${expect}`);
  console.log(`ok: ${how}: round ${round}, step ${s.drawn.step}, outcome ${s.outcome}`);
}

// The buttons: next round, then step to the end of the round.
await p.click("#next");
await p.click("#end");
await check(2, "buttons");
// The keyboard: next round, end of round.
await p.keyboard.press("]");
await p.keyboard.press("End");
await check(3, "keys");
// The timeline jumps to a round when clicked.
const last = rounds[rounds.length - 1].round;
await p.click(`#timeline div[data-round="${last}"]`);
await p.keyboard.press("End");
await check(last, "timeline");
// Stepping back moves one recorded step.
await p.keyboard.press("ArrowLeft");
const back = await p.evaluate(() => window.crl.lastDrawn.step);
const rows = traj.filter((r) => r[0] === last);
if (back !== rows[rows.length - 2][1]) fail(`step back shows step ${back}, expected ${rows[rows.length - 2][1]}`);
// Play advances.
await p.keyboard.press("Home");
await p.keyboard.press(" ");
await p.waitForTimeout(400);
await p.keyboard.press(" ");
const played = await p.evaluate(() => window.crl.lastDrawn.step);
if (!(played > 0)) fail("play did not advance");

// Every recorded step of both bodies lies on the canvas in each round's fitted view.
async function allOnCanvas(pg, how) {
  const off = await pg.evaluate(() => {
    const c = document.getElementById("arena"), bad = [];
    window.crl.data.rounds.forEach((r, i) => { window.crl.setRound(i); for (const st of r.steps) for (let a = 0; a < 2; a++) {
      const [u, v] = window.crl.px(st[4 * a], st[4 * a + 1]);
      if (!(u >= 0 && u <= c.width && v >= 0 && v <= c.height)) bad.push([r.round, st[8], a + 1, st[4 * a], st[4 * a + 1], u, v]);
    } });
    window.crl.setRound(0);
    return bad;
  });
  if (off.length) fail(`${how}: ${off.length} positions off the canvas, first (round, step, player, x, y, u, v) = ${off[0]}`);
  console.log(`ok: ${how}: every recorded position is on the canvas`);
}
await allOnCanvas(p, "fitted view");
// The view: Z zooms in about the centre, X back out, the wheel zooms, a drag pans by the drag,
// 0 and the "fit view" button restore the fitted view.
const view = () => p.evaluate(() => ({ ...window.crl.view }));
await p.keyboard.press("Home");
const fitted = await view();
await p.keyboard.press("z");
let v = await view();
if (!(Math.abs(v.scale / fitted.scale - 1.25) < 1e-9)) fail(`Z: scale ${v.scale}, expected 1.25 x ${fitted.scale}`);
await p.keyboard.press("x");
v = await view();
if (!(Math.abs(v.scale / fitted.scale - 1) < 1e-9)) fail(`X after Z: scale ${v.scale}, expected ${fitted.scale}`);
const box = await p.locator("#arena").boundingBox();
await p.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
await p.mouse.wheel(0, -300);
await p.waitForTimeout(100);
v = await view();
if (!(v.scale > fitted.scale)) fail(`wheel up did not zoom in: scale ${v.scale} vs ${fitted.scale}`);
await p.keyboard.press("0");
await p.mouse.move(box.x + 100, box.y + 100);
await p.mouse.down();
await p.mouse.move(box.x + 160, box.y + 140, { steps: 4 });
await p.mouse.up();
v = await view();
const [kx, ky] = await p.evaluate(() => { const c = document.getElementById("arena"); return [c.width / c.clientWidth, c.height / c.clientHeight]; });
const [ex, ey] = [fitted.cx - 60 * kx / fitted.scale, fitted.cy + 40 * ky / fitted.scale];
if (Math.abs(v.cx - ex) > 1e-6 || Math.abs(v.cy - ey) > 1e-6) fail(`drag by (60, 40) px: centre (${v.cx}, ${v.cy}), expected (${ex}, ${ey})`);
await p.click("#fit");
v = await view();
if (Math.abs(v.cx - fitted.cx) > 1e-9 || Math.abs(v.cy - fitted.cy) > 1e-9 || Math.abs(v.scale - fitted.scale) > 1e-9) fail("fit view did not restore the fitted view");
console.log("ok: zoom (Z, X, wheel), pan (drag) and fit view");

// A copy of the page whose player 2 ends the last round at y = -40: the fitted view holds it.
const html = fs.readFileSync(page, "utf8");
const m = html.match(/(<script id="crl-data" type="application\/json">)([\s\S]*?)(<\/script>)/);
if (!m) fail("no data block in the page");
const data = JSON.parse(m[2]);
const lr = data.rounds[data.rounds.length - 1].steps;
lr[lr.length - 1][4] = 25.0;
lr[lr.length - 1][5] = -40.0;
const far = path.join(path.dirname(path.resolve(page)), "replay-far.html");
fs.writeFileSync(far, html.replace(m[0], () => m[1] + JSON.stringify(data).replace(/</g, "\\u003c") + m[3]));
const p2 = await ctx.newPage();
p2.on("pageerror", (e) => errors.push(String(e)));
await p2.goto("file://" + far);
await p2.click(`#timeline div[data-round="${data.rounds[data.rounds.length - 1].round}"]`);
await p2.keyboard.press("End");
const farDrawn = await p2.evaluate(() => window.crl.lastDrawn.agents[1]);
if (farDrawn.world[1] !== -40) fail(`far page: player 2 drawn at ${farDrawn.world}, expected y = -40`);
await allOnCanvas(p2, "a path far out (player 2 at (25, -40))");
await browser.close();
if (errors.length) fail("page errors: " + errors.join("; "));
if (requests.length) fail("the page made network requests: " + requests.join(", "));
console.log("ok: no network requests; replay check passed");
