// soccerlab · Pen Football in the browser. The physics, the bots and the network's
// inference all run in soccerlab_web.wasm (soccerlab's core); this file only reads keys,
// paces the ticks at 30 per second and draws. No framework, nothing fetched from elsewhere.
'use strict';

(() => {
  const TICK_MS = 1000 / 30;
  // Controller codes of sl_set_seat.
  const C = { human: 0, dummy: 1, random: 2, atul: 3, greedy: 4, sample: 5 };
  const AGENTS = [
    ['sample', 'trained network (sampling)'],
    ['greedy', 'trained network (greedy)'],
    ['atul', 'atul (baseline bot)'],
    ['random', 'random keys'],
    ['dummy', 'dummy (no key)'],
  ];
  const $ = (id) => document.getElementById(id);
  const canvas = $('pitch');
  const ctx = canvas.getContext('2d');

  const api = {
    ready: null,
    exports: null,
    metrics: { firstFrameMs: null, wasmBytes: 0, agentBytes: 0, tickMs: null, drawMs: null },
    paused: false,
    seed: 1,
    seats: [C.human, C.atul],
    flash: 0,
    lastStatus: 0,
  };
  window.soccerlab = api;

  const keys = new Set();
  let ex = null; // wasm exports
  let haveNet = false;

  function message() {
    const n = ex.sl_message_len();
    return new TextDecoder().decode(new Uint8Array(ex.memory.buffer, ex.sl_message_ptr(), n));
  }

  function check(rc, what) {
    if (rc < 0) throw new Error(`${what}: ${message() || rc}`);
    return rc;
  }

  function hex(d) {
    return BigInt.asUintN(64, d).toString(16).padStart(16, '0');
  }

  api.digest = () => hex(ex.sl_digest());

  api.view = () => {
    const p = ex.sl_view();
    const v = new Float32Array(ex.memory.buffer, p, 16);
    return {
      red: [v[0], v[1]], blue: [v[2], v[3]], ball: [v[4], v[5]],
      score: [v[6], v[7]], ticks: v[8], maxTicks: v[9], over: v[10] === 1,
      result: ['', 'red', 'blue', 'draw'][v[11]], actions: [v[12], v[13]],
    };
  };

  // Screen keys (game key space: 1 left, 2 right, 4 jump) to a seat's own-frame action:
  // blue's left and right are mirrored, as the environment expects.
  function ownFrame(seat, bits) {
    if (seat === 0) return bits;
    return ((bits & 1) << 1) | ((bits & 2) >> 1) | (bits & 4);
  }
  function arrows() {
    return (keys.has('ArrowLeft') ? 1 : 0) | (keys.has('ArrowRight') ? 2 : 0) | (keys.has('ArrowUp') ? 4 : 0);
  }
  function wad() {
    return (keys.has('KeyA') ? 1 : 0) | (keys.has('KeyD') ? 2 : 0) | (keys.has('KeyW') ? 4 : 0);
  }
  function humanBits() {
    const mode = $('mode').value;
    if (mode === 'hvh') return [wad(), arrows()];
    const both = arrows() | wad();
    return [both, both];
  }

  function settings() {
    const mode = $('mode').value;
    const side = Number($('side').value);
    const red = C[$('red-agent').value];
    const blue = C[$('blue-agent').value];
    if (mode === 'hvh') return [C.human, C.human];
    if (mode === 'ava') return [red, blue];
    return side === 0 ? [C.human, blue] : [red, C.human];
  }

  function showControls() {
    const mode = $('mode').value;
    const side = Number($('side').value);
    $('side-l').style.display = mode === 'hva' ? '' : 'none';
    $('red-l').style.display = mode === 'ava' || (mode === 'hva' && side === 1) ? '' : 'none';
    $('blue-l').style.display = mode === 'ava' || (mode === 'hva' && side === 0) ? '' : 'none';
    $('keys').textContent = mode === 'hvh'
      ? 'Red: A / D to move, W to jump (twice for a double jump). Blue: arrow keys, ↑ to jump.'
      : mode === 'hva'
        ? 'Arrow keys (or A / D / W): move left and right, jump; jump again in the air for a double jump. Space starts a new game when one ends.'
        : 'Watching two agents. Space starts a new game when one ends.';
  }

  // A new game with the page's settings: preset, seed, seats. Rules 0: the original's
  // human game (first to 10, 1,800 ticks).
  api.newGame = (opts = {}) => {
    const preset = opts.preset ?? Number($('preset').value);
    const seed = opts.seed ?? Number($('seed').value || 1);
    const seats = opts.seats ?? settings();
    check(ex.sl_new(preset, opts.rules ?? 0, BigInt(seed)), 'new game');
    for (let s = 0; s < 2; s++) check(ex.sl_set_seat(s, seats[s]), `seat ${s}`);
    api.seed = seed;
    api.seats = seats;
    // The game's record: what a person pressed each tick (own frame), enough for the native
    // core to replay it with the same agents (`soccerlab pen web --verify`).
    const names = Object.keys(C);
    api.log = {
      preset: preset === 0 ? 'classic' : 'default',
      rules: (opts.rules ?? 0) === 0 ? 'match' : 'first-goal',
      seed,
      seats: seats.map((c) => names.find((n) => C[n] === c)),
      ticks: [],
    };
    api.flash = 0;
    api.lastStatus = 0;
    draw();
    // The time of one tick with these seats' agents, over 2,000 ticks on a copy of the game
    // (the page's timer resolves only 0.1 ms, too coarse for a single tick), measured once
    // the game has started.
    api.metrics.benchTickMs = undefined;
    clearTimeout(benchTimer);
    benchTimer = setTimeout(() => { api.metrics.benchTickMs = api.bench(2000); }, 700);
  };
  let benchTimer = 0;

  // One tick: the agents act inside the wasm (sl_tick), the people's keys come from here.
  api.tick = (human) => {
    const h = human ?? humanBits();
    const own = [ownFrame(0, h[0]), ownFrame(1, h[1])];
    const st = check(ex.sl_tick(own[0], own[1]), 'tick');
    api.log.ticks.push(own);
    api.lastStatus = st;
    if (st & (4 | 8)) api.flash = 30;
    return st;
  };

  // The record of the game so far, with the page's digest after it.
  api.gameLog = () => ({ ...api.log, digest: api.digest() });

  api.pause = () => { api.paused = true; $('pause').textContent = 'Resume'; };
  api.resume = () => { api.paused = false; $('pause').textContent = 'Pause'; last = performance.now(); acc = 0; };

  // Replays a recorded trajectory (a fixture's actions, own frame) on a fresh first-goal
  // game and returns the digest after every step; the live game is replaced.
  api.replay = ({ preset, seed, records }) => {
    check(ex.sl_new(preset, 1, BigInt(seed)), 'replay');
    const initial = api.digest();
    const digests = [];
    for (const r of records) {
      const st = check(ex.sl_step(r.a[0], r.a[1]), `replay step ${digests.length}`);
      digests.push(api.digest());
      if (st & 3) check(ex.sl_reset(BigInt('0x' + r.reset)), 'replay reset');
    }
    draw();
    return { initial, digests };
  };

  // Milliseconds per tick (agents' inference, physics, both seats) over `n` ticks on a
  // copy of the current game; the timer's coarse resolution is spread over the batch.
  api.bench = (n = 20000) => {
    const t0 = performance.now();
    ex.sl_bench(n);
    return (performance.now() - t0) / n;
  };

  // The last 300 tick and draw times; the page shows their medians (a single slow frame,
  // a compile tier-up or a pause, does not dominate).
  const tickTimes = [], drawTimes = [];
  function sample(list, dt) { list.push(dt); if (list.length > 300) list.shift(); }
  function median(list) { const s = [...list].sort((a, b) => a - b); return s[s.length >> 1]; }

  // ---------------------------------------------------------------- drawing
  // Scratch stage coordinates: origin at the centre, y up, 480 × 360; the canvas is 2x.
  const S = canvas.width / 480;
  const X = (x) => (x + 240) * S;
  const Y = (y) => (180 - y) * S;

  function circle(x, y, fill) {
    ctx.beginPath(); ctx.arc(X(x), Y(y), 10 * S, 0, 2 * Math.PI); ctx.fillStyle = '#000'; ctx.fill();
    ctx.beginPath(); ctx.arc(X(x), Y(y), 8 * S, 0, 2 * Math.PI); ctx.fillStyle = fill; ctx.fill();
  }

  function goal(sign, colour) {
    // The net: x beyond ±210 below the crossbar (y −40), as the goal test counts it; the
    // crossbar from ±205 outward, as the physics has it; a post block and a round top on
    // the outer side, as the original draws them.
    ctx.fillStyle = 'rgba(255,255,255,0.55)';
    const x0 = sign > 0 ? 210 : -240;
    ctx.fillRect(X(x0), Y(-40), 30 * S, 120 * S);
    ctx.strokeStyle = 'rgba(0,0,0,0.18)'; ctx.lineWidth = 1;
    for (let y = -150; y < -40; y += 10) { ctx.beginPath(); ctx.moveTo(X(x0), Y(y)); ctx.lineTo(X(x0 + 30), Y(y)); ctx.stroke(); }
    for (let x = x0; x <= x0 + 30; x += 10) { ctx.beginPath(); ctx.moveTo(X(x), Y(-40)); ctx.lineTo(X(x), Y(-160)); ctx.stroke(); }
    ctx.fillStyle = colour;
    const bx = sign > 0 ? 205 : -240;
    ctx.fillRect(X(bx), Y(-37), 35 * S, 6 * S);
    ctx.fillRect(X(sign > 0 ? 230 : -240), Y(-40), 10 * S, 20 * S);
    ctx.beginPath(); ctx.arc(X(230 * sign), Y(-50), 10 * S, 0, 2 * Math.PI); ctx.fill();
  }

  function clock(v) {
    const left = Math.max(0, v.maxTicks - v.ticks) / 30;
    const m = Math.floor(left / 60), s = Math.floor(left % 60);
    return `${m}:${String(s).padStart(2, '0')}`;
  }

  function draw() {
    const t0 = performance.now();
    const v = api.view();
    ctx.fillStyle = '#cfe8f7'; ctx.fillRect(0, 0, canvas.width, canvas.height);
    ctx.fillStyle = '#5a9e3a'; ctx.fillRect(0, Y(-160), canvas.width, canvas.height - Y(-160));
    ctx.fillStyle = '#3f7a27'; ctx.fillRect(0, Y(-160), canvas.width, 4 * S);
    ctx.strokeStyle = 'rgba(255,255,255,0.6)'; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.moveTo(X(0), Y(-160)); ctx.lineTo(X(0), Y(150)); ctx.setLineDash([6, 8]); ctx.stroke(); ctx.setLineDash([]);
    goal(-1, '#d33');
    goal(1, '#2b5fd9');
    circle(v.red[0], v.red[1], '#e33');
    circle(v.blue[0], v.blue[1], '#36f');
    circle(v.ball[0], v.ball[1], '#fff');
    ctx.fillStyle = '#111'; ctx.textAlign = 'center';
    ctx.font = `bold ${22 * S}px system-ui, sans-serif`;
    ctx.fillText(`${v.score[0]} – ${v.score[1]}`, X(0), Y(150));
    ctx.font = `${12 * S}px ui-monospace, monospace`;
    ctx.fillText(clock(v), X(0), Y(130));
    ctx.textAlign = 'left'; ctx.fillStyle = '#c22'; ctx.fillText(seatName(0), X(-232), Y(160));
    ctx.textAlign = 'right'; ctx.fillStyle = '#24c'; ctx.fillText(seatName(1), X(232), Y(160));
    ctx.textAlign = 'center';
    if (api.flash > 0) {
      ctx.fillStyle = `rgba(0,0,0,${Math.min(1, api.flash / 15)})`;
      ctx.font = `bold ${28 * S}px system-ui, sans-serif`;
      ctx.fillText('GOAL', X(0), Y(40));
    }
    if (v.over) {
      ctx.fillStyle = 'rgba(0,0,0,0.55)'; ctx.fillRect(0, Y(60), canvas.width, 60 * S);
      ctx.fillStyle = '#fff'; ctx.font = `bold ${20 * S}px system-ui, sans-serif`;
      const r = v.result === 'draw' ? 'Draw' : v.result === 'red' ? 'Red wins' : 'Blue wins';
      ctx.fillText(`${r} ${v.score[0]}–${v.score[1]} · Space for a new game`, X(0), Y(22));
    }
    $('clock').textContent = `tick ${v.ticks} / ${v.maxTicks} · ${clock(v)} left · seed ${api.seed}`;
    $('digest').textContent = api.digest();
    sample(drawTimes, performance.now() - t0);
    api.metrics.drawMs = median(drawTimes);
  }

  function seatName(s) {
    const c = api.seats[s];
    if (c === C.human) return 'person';
    return { 1: 'dummy', 2: 'random', 3: 'atul', 4: 'network (greedy)', 5: 'network (sampling)' }[c];
  }

  // ---------------------------------------------------------------- the loop
  let last = 0, acc = 0;
  function frame(now) {
    if (!api.paused) {
      acc += Math.min(now - last, 250);
      let n = 0;
      while (acc >= TICK_MS && n < 8) {
        acc -= TICK_MS; n++;
        if (api.view().over) { acc = 0; break; }
        const t0 = performance.now();
        api.tick();
        sample(tickTimes, performance.now() - t0);
        api.metrics.tickMs = median(tickTimes);
      }
      if (api.flash > 0) api.flash -= n;
      draw();
      const b = api.metrics.benchTickMs;
      $('perf').textContent = `one tick ${b === undefined ? '…' : (b * 1000).toFixed(1) + ' µs'}, draw ${(api.metrics.drawMs ?? 0).toFixed(2)} ms`;
    }
    // Time to first frame: from navigation start to the end of the first animation frame
    // that drew the game (wasm and agent fetched, compiled, loaded).
    if (api.metrics.firstFrameMs === null) api.metrics.firstFrameMs = performance.now();
    last = now;
    requestAnimationFrame(frame);
  }

  addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLInputElement) return;
    if (['ArrowLeft', 'ArrowRight', 'ArrowUp', 'ArrowDown', 'Space'].includes(e.code)) e.preventDefault();
    keys.add(e.code);
    if (e.code === 'Space' && api.view().over) { $('seed').value = String(api.seed + 1); api.newGame(); }
  });
  addEventListener('keyup', (e) => keys.delete(e.code));
  addEventListener('blur', () => keys.clear());

  // Reads a policy file's bytes into the wasm (an MLP or a feudal network); the seats that
  // played the previous network become people.
  function load(bytes) {
    if (bytes.length > ex.sl_input_capacity()) return false;
    new Uint8Array(ex.memory.buffer, ex.sl_input_ptr(), bytes.length).set(bytes);
    return ex.sl_load_policy(bytes.length) === 0;
  }
  api.loadPolicy = (bytes) => {
    haveNet = load(Uint8Array.from(bytes));
    if (!haveNet) throw new Error(message());
    return message();
  };

  async function start() {
    for (const sel of document.querySelectorAll('select.agent')) {
      for (const [v, label] of AGENTS) sel.add(new Option(label, v));
    }
    const [wasm, agent] = await Promise.all([
      fetch('soccerlab_web.wasm').then((r) => { if (!r.ok) throw new Error(`soccerlab_web.wasm: ${r.status}`); return r.arrayBuffer(); }),
      fetch('agent.slpol').then((r) => (r.ok ? r.arrayBuffer() : null)).catch(() => null),
    ]);
    api.metrics.wasmBytes = wasm.byteLength;
    const { instance } = await WebAssembly.instantiate(wasm, {});
    ex = instance.exports;
    api.exports = ex;
    if (agent) {
      api.metrics.agentBytes = agent.byteLength;
      haveNet = load(new Uint8Array(agent));
      $('agent-info').textContent = haveNet ? `Trained agent: ${message()}.` : `Trained agent not loaded: ${message()}.`;
    } else {
      $('agent-info').textContent = 'No trained agent in this page (agent.slpol); the bots are available.';
    }
    for (const sel of document.querySelectorAll('select.agent')) {
      for (const o of sel.options) if (!haveNet && (o.value === 'sample' || o.value === 'greedy')) o.disabled = true;
      sel.value = haveNet ? 'sample' : 'atul';
    }
    const q = new URLSearchParams(location.search);
    if (q.has('seed')) $('seed').value = q.get('seed');
    if (q.has('preset')) $('preset').value = q.get('preset') === 'classic' ? '0' : '1';
    if (q.has('mode')) $('mode').value = q.get('mode');
    showControls();
    for (const id of ['mode', 'side', 'red-agent', 'blue-agent', 'preset']) {
      $(id).addEventListener('change', () => { showControls(); api.newGame(); $(id).blur(); });
    }
    $('new').addEventListener('click', (e) => { api.newGame(); e.target.blur(); });
    $('pause').addEventListener('click', (e) => { api.paused ? api.resume() : api.pause(); e.target.blur(); });
    api.newGame();
    last = performance.now();
    requestAnimationFrame(frame);
  }

  api.ready = start().catch((e) => {
    $('agent-info').textContent = `The game failed to start: ${e.message}`;
    throw e;
  });
})();
