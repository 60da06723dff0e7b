import { test } from "node:test";
import assert from "node:assert/strict";
import { existsSync, readFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const root = join(dirname(fileURLToPath(import.meta.url)), "..");

test("the package resolves by its name, with type declarations and one runtime dependency", async () => {
  const svdag = await import("svdag"); // the package's self-reference, through "exports"
  for (const name of ["SvdagReader", "RangeReader", "FetchRangeSource", "MemorySource", "SvdagError", "NotAvailableError", "xxh64"]) {
    assert.equal(typeof svdag[name], "function", name);
  }
  const pkg = JSON.parse(readFileSync(join(root, "package.json"), "utf8"));
  assert.equal(pkg.type, "module");
  assert.deepEqual(Object.keys(pkg.dependencies), ["fzstd"]);
  assert.ok(existsSync(join(root, pkg.exports["."].types)));
  const types = readFileSync(join(root, "dist", "reader.d.ts"), "utf8");
  assert.match(types, /static open\(data: Uint8Array \| ArrayBuffer, options\?: OpenOptions\): SvdagReader;/);
});
