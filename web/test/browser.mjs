// The browser test of the Pen Football page: Debian's Chromium (/usr/bin/chromium, never a
// downloaded browser) driven by playwright-core, against the page served by
// `soccerlab pen web --serve`.
//
//   node web/test/browser.mjs            (after `npm ci` in web/test; .ci/run does both)
//
// It checks that the page starts, that a held arrow key moves the player, that a goal
// scored with the keyboard changes the score, that the fixtures' actions replayed in the
// page give the fixtures' digests step for step (the conformance tests' digests), and that
// games played in the page — a person against the network, two people, the network
// against itself — replay on the native core to the same digest (`soccerlab pen web
// --verify`). It measures the time to first frame and the time of one tick with the
// agents' inference, and saves a screenshot and a report under target/web-test/.
//
// SOCCERLAB_BIN names the binary (default target/debug/soccerlab, built by `cargo test`).
import { chromium } from 'playwright-core';
import { spawn, execFileSync } from 'node:child_process';
import { mkdirSync, mkdtempSync, readFileSync, writeFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const BIN = process.env.SOCCERLAB_BIN || join(ROOT, 'target/debug/soccerlab');
const OUT = join(ROOT, 'target/web-test');
const FLAGS = ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync'];
const LIMIT_MS = 180_000;

let server = null;
let context = null;
let profile = null;
const failures = [];
const report = {};

function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures.push(what);
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function cleanup() {
  if (context) await context.close().catch(() => {});
  if (server) server.kill();
  if (profile) rmSync(profile, { recursive: true, force: true });
}

const timer = setTimeout(async () => {
  console.error(`browser test: over ${LIMIT_MS / 1000} s, stopping`);
  await cleanup();
  process.exit(1);
}, LIMIT_MS);

function startServer() {
  return new Promise((ok, fail) => {
    server = spawn(BIN, ['pen', 'web', '--serve', '--port', '0'], { stdio: ['ignore', 'pipe', 'inherit'] });
    let out = '';
    server.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/http:\/\/127\.0\.0\.1:\d+\//);
      if (m) ok(m[0]);
    });
    server.on('exit', (code) => fail(new Error(`soccerlab pen web --serve exited (${code}): ${out}`)));
    server.on('error', fail);
  });
}

// A fixture's readable form: header seed and initial digest, then per step the actions,
// the digest after it and the seed of the reset that follows an ended episode.
function readFixture(name) {
  const text = readFileSync(join(ROOT, 'fixtures/pen', `${name}.txt`), 'utf8');
  const h = text.match(/seed (\d+)\s+records (\d+)\s+initial digest ([0-9a-f]{16})/);
  const records = [];
  for (const line of text.split('\n')) {
    const m = line.match(/^t\s+(\d+) a \[(\d+) (\d+)\] r \[[^\]]*\] (\S+) ([0-9a-f]{16})(?: reset ([0-9a-f]{16}))?$/);
    if (m) records.push({ a: [Number(m[2]), Number(m[3])], digest: m[5], reset: m[6] ?? null });
  }
  if (!h || records.length !== Number(h[2])) throw new Error(`${name}: unreadable fixture`);
  return { seed: Number(h[1]), initial: h[3], records };
}

// A feudal policy file (kind `feudal`, sizes [H, G, horizon, mean]) with arbitrary
// parameters, framed as soccerlab's checkpoints are: SLCK, version 1, PENP, payload length,
// postcard payload, FNV-1a 64 of the payload. Nothing on this branch trains one yet.
function feudalFile(h, g, horizon, mean) {
  const o = 12;
  const count = (o + 1) * h + (h + 1) * g + 2 * g + (g + 1) * h + (h + 1) * (g + 1) + g
    + (o + 1) * h + (h + 1) * h + (h + 1) * (6 * g + 7);
  const bytes = [];
  const varint = (v) => { do { let b = v & 0x7f; v = Math.floor(v / 128); bytes.push(v ? b | 0x80 : b); } while (v); };
  const str = (t) => { varint(t.length); for (const c of Buffer.from(t)) bytes.push(c); };
  str('feudal');
  varint(4); for (const v of [h, g, horizon, mean]) varint(v);
  varint(count);
  const f = new DataView(new ArrayBuffer(4));
  let x = 12345;
  for (let k = 0; k < count; k++) {
    x = (x * 1103515245 + 12345) % 2147483648;
    f.setFloat32(0, (x / 2147483648 - 0.5) * 0.6, true);
    for (let b = 0; b < 4; b++) bytes.push(f.getUint8(b));
  }
  varint(0); varint(0); str('default'); str('score');
  let hash = 0xcbf29ce484222325n;
  for (const b of bytes) hash = ((hash ^ BigInt(b)) * 0x100000001b3n) & 0xffffffffffffffffn;
  const head = Buffer.alloc(18);
  head.write('SLCK', 0); head.writeUInt16LE(1, 4); head.write('PENP', 6); head.writeBigUInt64LE(BigInt(bytes.length), 10);
  const sum = Buffer.alloc(8); sum.writeBigUInt64LE(hash);
  return Buffer.concat([head, Buffer.from(bytes), sum]);
}

function verifyNative(name, log, agent) {
  const file = join(OUT, `${name}.json`);
  writeFileSync(file, JSON.stringify(log));
  try {
    const args = ['pen', 'web', '--verify', file, ...(agent ? ['--agent', agent] : [])];
    const out = execFileSync(BIN, args, { encoding: 'utf8' });
    console.log(`     ${out.trim().split('\n')[0]}`);
    return true;
  } catch (e) {
    console.log(`     ${(e.stdout || '') + (e.stderr || '')}`);
    return false;
  }
}

async function main() {
  mkdirSync(OUT, { recursive: true });
  const url = await startServer();
  console.log(`page: ${url}`);
  profile = mkdtempSync(join(tmpdir(), 'soccerlab-chromium-'));
  context = await chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium',
    headless: true,
    args: FLAGS,
    viewport: { width: 1000, height: 1000 },
  });
  const page = context.pages()[0] ?? await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });

  // 1. The page starts: wasm and agent loaded, a first frame drawn.
  await page.goto(url);
  await page.waitForFunction(() => window.soccerlab && window.soccerlab.metrics.firstFrameMs !== null, null, { timeout: 20_000 });
  const m = await page.evaluate(() => window.soccerlab.metrics);
  report.firstFrameMs = m.firstFrameMs;
  report.wasmBytes = m.wasmBytes;
  report.agentBytes = m.agentBytes;
  const info = await page.textContent('#agent-info');
  check(info.startsWith('Trained agent: 12-64-64-7 network'), `the shipped agent loads (${info.trim()})`);
  console.log(`     time to first frame ${m.firstFrameMs.toFixed(0)} ms; wasm ${m.wasmBytes} B, agent ${m.agentBytes} B`);

  // 2. A person (red, arrow keys) against the network: holding → moves red right.
  const view = () => page.evaluate(() => window.soccerlab.view());
  await page.waitForFunction(() => window.soccerlab.view().ticks >= 10);
  const before = await view();
  await page.keyboard.down('ArrowRight');
  await sleep(700);
  await page.keyboard.up('ArrowRight');
  const after = await view();
  check(after.red[0] > before.red[0] + 40, `ArrowRight moves red: x ${before.red[0].toFixed(1)} -> ${after.red[0].toFixed(1)}`);
  await page.keyboard.down('ArrowUp');
  await sleep(150);
  const jumping = await view();
  await page.keyboard.up('ArrowUp');
  check(jumping.red[1] > -151, `ArrowUp jumps: y ${jumping.red[1].toFixed(1)}`);
  await sleep(1500);
  const hva = await page.evaluate(() => window.soccerlab.gameLog());
  check(hva.seats[0] === 'human' && hva.seats[1] === 'sample', `seats ${hva.seats.join(' vs ')}`);
  check(verifyNative('hva', hva), `a person against the network (${hva.ticks.length} ticks) replays natively to the page's digest ${hva.digest}`);

  // 3. Two people: red (A/D/W) scores with the keyboard once the ball has settled.
  await page.selectOption('#mode', 'hvh');
  await page.waitForFunction(() => window.soccerlab.view().ticks >= 35);
  const s0 = (await view()).score;
  await page.keyboard.down('d');
  await page.waitForFunction((s) => window.soccerlab.view().score[0] > s, s0[0], { timeout: 15_000 }).catch(() => {});
  await page.keyboard.up('d');
  const s1 = (await view()).score;
  check(s1[0] === s0[0] + 1 && s1[1] === s0[1], `holding D scores for red: ${s0.join('-')} -> ${s1.join('-')}`);
  await sleep(100);
  await page.screenshot({ path: join(OUT, 'pen-web-goal.png') });
  const hvh = await page.evaluate(() => window.soccerlab.gameLog());
  check(verifyNative('hvh-goal', hvh), `the keyboard goal (${hvh.ticks.length} ticks) replays natively to the page's digest ${hvh.digest}`);

  // 4. The network against itself (sampling), classic preset.
  await page.selectOption('#preset', '0');
  await page.selectOption('#mode', 'ava');
  await page.waitForFunction(() => window.soccerlab.view().ticks >= 10);
  const rate = await page.evaluate(async () => {
    const a = window.soccerlab;
    const t0 = [a.view().ticks, performance.now()];
    await new Promise((r) => setTimeout(r, 3000));
    return (a.view().ticks - t0[0]) / ((performance.now() - t0[1]) / 1000);
  });
  report.ticksPerSecond = rate;
  check(rate > 27 && rate < 33, `the game runs at 30 ticks per second: ${rate.toFixed(1)} measured over 3 s`);
  const ava = await page.evaluate(() => window.soccerlab.gameLog());
  check(ava.seats[0] === 'sample' && ava.seats[1] === 'sample' && ava.preset === 'classic', `seats ${ava.seats.join(' vs ')}, ${ava.preset}`);
  check(verifyNative('ava', ava), `the network against itself (${ava.ticks.length} ticks) replays natively to the page's digest ${ava.digest}`);

  // 5. Frame time: one tick with both seats' inference (network sampling, both sides),
  //    averaged over a batch on a copy of the game; the live loop's own tick and draw times.
  await page.screenshot({ path: join(OUT, 'pen-web.png') });
  const perf = await page.evaluate(() => {
    const a = window.soccerlab;
    const live = { tickMs: a.metrics.tickMs, drawMs: a.metrics.drawMs };
    a.pause();
    const runs = (seats) => {
      a.newGame({ preset: 1, seed: 9, seats });
      a.bench(2000);
      return [a.bench(20000), a.bench(20000), a.bench(20000)];
    };
    return { ...live, two: runs([5, 5]), one: runs([0, 5]), bots: runs([3, 3]) };
  });
  Object.assign(report, { tickTwoNetworksMs: perf.two, tickOneNetworkMs: perf.one, tickTwoAtulMs: perf.bots, liveTickMs: perf.tickMs, drawMs: perf.drawMs });
  const us = (xs) => xs.map((x) => (x * 1000).toFixed(2)).join(' / ');
  console.log(`     one tick (µs, 3 batches of 20,000): both sides the network ${us(perf.two)}; one side ${us(perf.one)}; atul against atul ${us(perf.bots)}`);
  console.log(`     live loop medians (the page timer resolves 0.1 ms): tick ${(perf.tickMs * 1000).toFixed(0)} µs, draw ${perf.drawMs.toFixed(2)} ms`);

  // 6. A feudal network loaded into the page plays itself; the native core, with the
  //    feudal policy acting natively (tanh, LayerNorm, Gaussian goals through libm), agrees.
  const feudal = join(OUT, 'feudal.slpol');
  writeFileSync(feudal, feudalFile(32, 8, 5, 0));
  const fmsg = await page.evaluate((b) => window.soccerlab.loadPolicy(b), [...readFileSync(feudal)]);
  check(fmsg.startsWith('feudal network (hidden 32, goal 8, window 5'), `a feudal policy loads: ${fmsg}`);
  const fl = await page.evaluate(() => {
    const a = window.soccerlab;
    a.newGame({ preset: 1, seed: 3, seats: [5, 4] });
    for (let t = 0; t < 600 && !a.view().over; t++) a.tick([0, 0]);
    const log = a.gameLog();
    a.bench(2000);
    return { ...log, benchMs: [a.bench(20000), a.bench(20000), a.bench(20000)] };
  });
  const { benchMs: feudalMs, ...flLog } = fl;
  report.tickTwoFeudal32Ms = feudalMs;
  console.log(`     one tick, a 32-unit feudal network on both sides (µs): ${feudalMs.map((x) => (x * 1000).toFixed(2)).join(' / ')}`);
  check(verifyNative('feudal', flLog, feudal), `the feudal network against itself (${fl.ticks.length} ticks) replays natively to the page's digest ${fl.digest}`);

  // 7. The fixtures' actions in the page give the fixtures' digests, every step.
  for (const [name, preset] of [['pen-classic-2p-schedule-a', 0], ['pen-default-2p-random', 1], ['pen-classic-atul-vs-atul', 0]]) {
    const f = readFixture(name);
    const got = await page.evaluate((arg) => window.soccerlab.replay(arg), { preset, seed: f.seed, records: f.records });
    const bad = f.records.findIndex((r, i) => r.digest !== got.digests[i]);
    check(got.initial === f.initial && bad === -1,
      `${name}: ${f.records.length} steps, digests equal to the fixture's${bad >= 0 ? ` (first difference at step ${bad})` : ''}; last ${got.digests.at(-1)}`);
  }
  check(errors.length === 0, `no errors in the page${errors.length ? ': ' + errors.join('; ') : ''}`);
  writeFileSync(join(OUT, 'report.json'), JSON.stringify(report, null, 2) + '\n');
  console.log(`screenshots and report: ${OUT}`);
}

main()
  .catch((e) => { failures.push(String(e && e.stack || e)); console.error(e); })
  .finally(async () => {
    clearTimeout(timer);
    await cleanup();
    console.log(failures.length ? `browser test: ${failures.length} failed` : 'browser test: all passed');
    process.exit(failures.length ? 1 : 0);
  });
