#!/usr/bin/env node
// Runs a wasm32-wasip1 program (a cargo test binary, or `cargo run --target wasm32-wasip1`)
// in Node's built-in WASI (Node >= 20), so wasm tests need no wasmtime.
//
//   tools/wasi-run.mjs PROGRAM.wasm [ARGS...]
//
// cargo calls it as the target runner (.cargo/config.toml). It is executable and named there
// by a path with a slash, which cargo resolves relative to the workspace root (the parent of
// .cargo/), not the current directory: `cargo test` starts each test binary in its *package*
// directory, so a `["node", "tools/wasi-run.mjs"]` runner would break there.
//
// Sandbox: the process sees its environment, its arguments, and two directories:
//   - `.`, the current directory (a package directory under `cargo test`; wherever cargo
//     was started under `cargo run`), for relative paths;
//   - the workspace root (this script's parent directory) under its own absolute path, so
//     absolute paths built from `env!("CARGO_MANIFEST_DIR")` (e.g.
//     `/…/tests/../fixtures/grid/…`) resolve as on the host. Nothing outside it is visible.
// Exit status: the program's own exit code (`proc_exit`, or 0 when `_start` returns); a trap
// (a panic under panic=abort, `std::process::abort`, `unreachable`) exits with 134 like SIGABRT.
import { readFile } from 'node:fs/promises';
import { fileURLToPath } from 'node:url';
import process from 'node:process';

// node:wasi is still flagged experimental in Node 20; drop only that warning, keep the rest.
const warn = process.listeners('warning');
process.removeAllListeners('warning');
process.on('warning', (w) => {
  if (w.name === 'ExperimentalWarning' && /WASI/.test(w.message)) return;
  for (const l of warn) l(w);
});
const { WASI } = await import('node:wasi');

const [file, ...args] = process.argv.slice(2);
if (!file) {
  process.stderr.write('usage: wasi-run.mjs PROGRAM.wasm [ARGS...]\n');
  process.exit(2);
}

const root = fileURLToPath(new URL('..', import.meta.url)).replace(/\/+$/, '') || '/';
const cwd = process.cwd();
const preopens = { '.': '.' };
preopens[root] = root;
// Outside the workspace (e.g. a crate elsewhere using this runner), also map the current
// directory under its absolute name. Not inside it: wasi-libc picks the longest matching
// preopen, and `/root/tests/../fixtures` must resolve against the root, not escape `tests/`.
if (cwd !== root && !cwd.startsWith(root === '/' ? '/' : root + '/')) preopens[cwd] = cwd;

const wasi = new WASI({
  version: 'preview1',
  args: [file, ...args],
  env: process.env,
  preopens,
  returnOnExit: true,
});

let code;
try {
  const module = await WebAssembly.compile(await readFile(file));
  const instance = await WebAssembly.instantiate(module, wasi.getImportObject());
  code = wasi.start(instance);
} catch (e) {
  process.stderr.write(`wasi-run: ${file}: ${e && e.stack ? e.stack : e}\n`);
  code = e instanceof WebAssembly.RuntimeError ? 134 : 1;
}
process.exitCode = code;
