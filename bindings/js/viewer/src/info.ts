// The info panel: what `svdag info` prints, from what has been fetched.

import type { RangeReader } from "../../src/index.js";

const TYPE_NAMES: Record<number, string> = {
  0x0001: "metadata", 0x0010: "geometry-info", 0x0011: "geometry-level", 0x0012: "part-table",
  0x0020: "attribute-raw", 0x0030: "color-legacy-ib", 0x0031: "color-fixed-ia", 0x0032: "color-native", 0x0038: "chunk-index",
};

export function describe(r: RangeReader): string {
  const h = r.reader.header!;
  const lines: string[] = [];
  lines.push(`format version ${h.versionMajor}.${h.versionMinor}, ${h.fileSize} bytes, features 0x${h.requiredFeatures.toString(16)}`);
  lines.push(`sections: ${h.sectionCount}`);
  for (const e of r.directory) {
    const name = TYPE_NAMES[e.type] ?? `0x${e.type.toString(16)}`;
    lines.push(`  ${String(e.index).padStart(2)} ${name.padEnd(16)} ${e.required ? "req" : "opt"} @${e.offset} ${e.storedLength} B${e.codec === 1 ? ` zstd -> ${e.decodedLength}` : ""} param ${e.param}`);
  }
  const info = r.reader.info;
  if (info) {
    lines.push(`depth ${info.depth} (${2 ** info.depth}^3), counters ${["per-node", "per-pointer", "none"][info.counterMode]}, attributes ${info.attributeMode ? "LOD" : "leaf"}`);
    lines.push(`voxels ${info.voxelCount}, attributes ${info.attributeCount}, origin ${info.origin.join(" ")}`);
  }
  const parts = r.reader.parts;
  if (parts) parts.forEach((p, i) => lines.push(`part ${i}: root level ${p.rootLevel}, depth ${p.depth}, ${p.voxelCount} voxels`));
  for (const e of r.streamEntries()) {
    const s = r.reader.stream(e.param);
    if (s) lines.push(`stream ${e.param}: ${s.codec}, ${s.channelCount} x ${s.channelType}, ${s.semantic}, ${s.elementCount} elements${s.chunkCount ? `, ${s.chunkCount} chunks` : ""}`);
    else lines.push(`stream ${e.param}: ${TYPE_NAMES[e.type]} (not fetched yet)`);
  }
  const meta = r.reader.metadata;
  if (meta) for (const m of meta) lines.push(`${m.key}: ${new TextDecoder().decode(m.value).slice(0, 120)}`);
  return lines.join("\n");
}
