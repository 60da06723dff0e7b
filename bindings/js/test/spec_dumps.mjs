// The byte dumps of spec/svdag-format.md (the worked example of section 13
// and the payload examples of 9.4 and 9.6), read from the spec itself so
// that the tests follow the text.

import { readFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
export const REPO = join(here, "..", "..", "..");
export const SPEC = readFileSync(join(REPO, "spec", "svdag-format.md"), "utf8");

/** The bytes of the first ```KIND block of the spec. */
export function specDump(kind) {
  const start = SPEC.indexOf("```" + kind + "\n");
  if (start < 0) throw new Error(`no ${kind} block in the spec`);
  const end = SPEC.indexOf("```", start + 3 + kind.length);
  const bytes = [];
  for (const line of SPEC.slice(start, end).split("\n").slice(1)) {
    if (!line.trim() || line.startsWith(";")) continue;
    const [offset, rest] = line.split(":");
    if (parseInt(offset, 16) !== bytes.length) throw new Error(`${kind}: line ${offset} does not continue at ${bytes.length}`);
    for (const hex of rest.split(";")[0].trim().split(/\s+/)) if (hex) bytes.push(parseInt(hex, 16));
  }
  return new Uint8Array(bytes);
}

/** Rows of the markdown table after `<!-- table: NAME -->`. */
export function specTable(name) {
  const start = SPEC.indexOf(`<!-- table: ${name} -->`);
  const rows = [];
  for (const line of SPEC.slice(start).split("\n").slice(1)) {
    if (!line.startsWith("|")) { if (rows.length) break; continue; }
    rows.push(line.split("|").slice(1, -1).map((c) => c.trim()));
  }
  return rows.slice(2);
}
