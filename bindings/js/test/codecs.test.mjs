import { test } from "node:test";
import assert from "node:assert/strict";
import { SvdagError } from "../dist/index.js";
import { parseLegacyIb } from "../dist/codecs/legacy_ib.js";
import { parseNative } from "../dist/codecs/native.js";
import { parseFixedIa } from "../dist/codecs/fixed_ia.js";
import { decodeZstdFrame } from "../dist/zstd.js";
import { specDump } from "./spec_dumps.mjs";

function decodeAll(decoder) {
  const out = new Uint8Array(3 * decoder.count);
  decoder.decodeAll(out, 0);
  const one = new Uint8Array(3);
  const colours = [];
  for (let i = 0; i < decoder.count; i++) {
    decoder.decode(i, one, 0);
    assert.deepEqual([...one], [...out.subarray(3 * i, 3 * i + 3)], `colour ${i}: one by one and all at once agree`);
    colours.push([...one]);
  }
  return colours;
}

test("the legacy-ib example of spec 9.4 decodes to its table", () => {
  const section = specDump("svdag-payload");
  const colours = decodeAll(parseLegacyIb(section.subarray(32), 12, 32));
  assert.deepEqual(colours, [
    [255, 128, 0], [255, 128, 0],
    [0, 255, 0], [255, 0, 0], [0, 255, 0],
    [85, 85, 85], [170, 170, 170],
    [118, 116, 159], [153, 150, 70],
    [8, 8, 24], [123, 121, 124], [255, 251, 239],
  ]);
});

test("the native example of spec 9.6 decodes to its table", () => {
  const section = specDump("svdag-native-payload");
  const colours = decodeAll(parseNative(section.subarray(32), 6, 32));
  assert.deepEqual(colours, [[255, 0, 0], [255, 0, 0], [0, 0, 0], [84, 84, 84], [171, 171, 171], [255, 255, 255]]);
});

test("the native example with a literal block decodes to its table", () => {
  const section = specDump("svdag-native-literal-payload");
  const colours = decodeAll(parseNative(section.subarray(32), 5, 32));
  assert.deepEqual(colours, [[255, 0, 136], [255, 0, 136], [12, 34, 56], [255, 0, 128], [7, 7, 7]]);
  // bpw field 6 stays invalid [NAT-007]
  const broken = section.subarray(32).slice();
  broken[49] = 6 | (2 << 3);
  assert.throws(() => parseNative(broken, 5, 32), (e) => e instanceof SvdagError && e.rule === "NAT-007");
});

test("fixed-ia reconstructs with the integer rule of [LEG-021]", () => {
  // 5 colours, bpw 2, blocks at 0 (black..white) and 3 (red..blue).
  const p = new Uint8Array(40);
  const v = new DataView(p.buffer);
  v.setUint32(0, 2, true);
  v.setBigUint64(8, 2n, true);
  v.setUint32(16, 0, true);
  v.setUint32(20, 3, true);
  v.setUint32(24, 0xffff0000, true); // e0 black, e1 white
  v.setUint32(28, 0xf800001f, true); // e0 red, e1 blue
  v.setUint32(32, 0b00011011_00000000_00000000_00000000, true); // weights 0 1 2 3 0, MSB first
  const colours = decodeAll(parseFixedIa(p, 5, 0));
  assert.deepEqual(colours, [[0, 0, 0], [85, 85, 85], [170, 170, 170], [0, 0, 255], [255, 0, 0]]);
});

test("every single-byte change of a codec payload is either refused or decodes in bounds", () => {
  const section = specDump("svdag-native-payload");
  for (const [parse, payload, n] of [[parseNative, specDump("svdag-native-payload").subarray(32), 6], [parseLegacyIb, specDump("svdag-payload").subarray(32), 12]]) {
    for (let i = 0; i < payload.length; i++) {
      const damaged = payload.slice();
      damaged[i] ^= 0xff;
      try {
        const colours = decodeAll(parse(damaged, n, 0));
        for (const c of colours) for (const x of c) assert.ok(x >= 0 && x <= 255);
      } catch (e) {
        assert.ok(e instanceof SvdagError, `byte ${i}: ${e}`);
      }
    }
  }
  assert.ok(section.length > 0);
});

const hex = (s) => new Uint8Array(s.match(/../g).map((h) => parseInt(h, 16)));
const text = "svdag js test payload ".repeat(50);
// zstd -19 --check of `text`; the same without checksum and without content size (stdin).
const withChecksum = hex("28b52ffd644c03f50000b07376646167206a732074657374207061796c6f616420010066c87f3601083489dd");
const withoutSize = hex("28b52ffd0058f50000b07376646167206a732074657374207061796c6f616420010066c87f3601");

test("a zstd frame decodes to exactly decoded_length bytes", () => {
  assert.equal(new TextDecoder().decode(decodeZstdFrame(withChecksum, 1100, "DIR-003", 0)), text);
  assert.equal(new TextDecoder().decode(decodeZstdFrame(withoutSize, 1100, "DIR-003", 0)), text);
});

test("zstd frames that are not exactly one frame of decoded_length bytes are codec errors", () => {
  const codec = (e) => e instanceof SvdagError && e.errorClass === "codec" && e.rule === "DIR-003";
  assert.throws(() => decodeZstdFrame(withChecksum, 1099, "DIR-003", 0), codec, "declared content size differs");
  assert.throws(() => decodeZstdFrame(new Uint8Array([...withChecksum, 0]), 1100, "DIR-003", 0), codec, "a byte after the frame");
  assert.throws(() => decodeZstdFrame(withChecksum.subarray(0, withChecksum.length - 1), 1100, "DIR-003", 0), codec, "cut short");
  const badChecksum = withChecksum.slice();
  badChecksum[badChecksum.length - 1] ^= 1;
  assert.throws(() => decodeZstdFrame(badChecksum, 1100, "DIR-003", 0), codec, "content checksum");
  assert.throws(() => decodeZstdFrame(withoutSize, 1 << 30, "DIR-003", 0), codec, "a gigabyte from 39 bytes");
  assert.throws(() => decodeZstdFrame(new Uint8Array(64).fill(7), 100, "DIR-003", 0), codec, "garbage");
  for (let i = 0; i < withChecksum.length; i++) {
    const damaged = withChecksum.slice();
    damaged[i] ^= 0x40;
    try {
      assert.equal(decodeZstdFrame(damaged, 1100, "DIR-003", 0).length, 1100);
    } catch (e) {
      assert.ok(codec(e), `byte ${i}: ${e}`);
    }
  }
});
