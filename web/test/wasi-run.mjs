// Runs a WebAssembly program built for wasm32-wasip1 on Node.js: the
// runner of scripts/wasm-test.sh (cargo's target runner), so that the
// SIMD128 paths the web page takes are tested by the library's own tests.
//   node wasi-run.mjs [--dir DIR | --scratch DIR]... PROGRAM.wasm ARGS...
// Each --dir DIR (an absolute path) is read into memory and given to the
// program at its own path, each --scratch DIR given to it empty, and /tmp
// too (std::env::temp_dir there): what the program writes stays in
// memory. The program sees the PHONG_* and
// RUST_* environment variables, and writes to this process's stdout and
// stderr. (A JavaScript WASI, @bjorn3/browser_wasi_shim, rather than
// node:wasi: Node.js 20's was seen to crash now and then as a test binary
// ended.)
import { WASI, File, Directory, PreopenDirectory, OpenFile, ConsoleStdout } from "@bjorn3/browser_wasi_shim";
import { readFile, readdir } from "node:fs/promises";
import { join } from "node:path";

const args = process.argv.slice(2);
const dirs = [];
const scratch = ["/tmp"];
while (args[0] === "--dir" || args[0] === "--scratch") {
  (args[0] === "--dir" ? dirs : scratch).push(args[1]);
  args.splice(0, 2);
}
const [program, ...rest] = args;

async function tree(path) {
  const entries = new Map();
  for (const entry of await readdir(path, { withFileTypes: true })) {
    const full = join(path, entry.name);
    if (entry.isDirectory()) entries.set(entry.name, await tree(full));
    else if (entry.isFile()) entries.set(entry.name, new File(await readFile(full)));
  }
  return new Directory(entries);
}

const out = (stream) => new ConsoleStdout((bytes) => stream.write(bytes));
const fds = [new OpenFile(new File([])), out(process.stdout), out(process.stderr)];
for (const dir of dirs) fds.push(new PreopenDirectory(dir, (await tree(dir)).contents));
for (const dir of scratch) fds.push(new PreopenDirectory(dir, new Map()));
const env = Object.entries(process.env)
  .filter(([k]) => /^(PHONG|RUST)_/.test(k))
  .map(([k, v]) => `${k}=${v}`);
const wasi = new WASI([program, ...rest], env, fds, { debug: false });
const module = await WebAssembly.compile(await readFile(program));
const instance = await WebAssembly.instantiate(module, { wasi_snapshot_preview1: wasi.wasiImport });
// (a trap, such as a panic's abort, is thrown: Node.js then exits with 1)
process.exitCode = wasi.start(instance);
