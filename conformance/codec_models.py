"""Decoders of the colour codecs written from spec sections 9.2 to 9.6
alone, so that the reference decoder's colours are checked against an
independent reading of the rules. Python standard library only."""

import bisect
import struct

from model import SECTION_CHUNK_INDEX, directory

CODEC_TYPES = {"legacy-ib": 0x0030, "fixed-ia": 0x0031, "native": 0x0032}



def expand565(e):
    r5, g6, b5 = e & 31, (e >> 5) & 63, e >> 11
    return ((r5 << 3) | (r5 >> 2), (g6 << 2) | (g6 >> 4), (b5 << 3) | (b5 >> 2))  # [LEG-020]


def lerp(e0, e1, w, bpw):
    d = (1 << bpw) - 1
    return tuple((a * (d - w) + b * w + d // 2) // d for a, b in zip(e0, e1))  # [LEG-021]


def msb_bits(words, position, bpw):
    """bpw bits at stream bit `position`, most significant first ([LEG-013])."""
    value = 0
    for q in range(position, position + bpw):
        value = (value << 1) | ((words[q // 32] >> (31 - q % 32)) & 1)
    return value


def decode_legacy_ib(payload, n):
    macro_count, block_count, weight_words = struct.unpack_from("<QQQ", payload, 0)
    at = 24
    macros = [struct.unpack_from("<QQ", payload, at + 16 * m) for m in range(macro_count)]
    at += 16 * macro_count
    headers = struct.unpack_from("<%dI" % block_count, payload, at)
    at += 4 * block_count
    colors = struct.unpack_from("<%dI" % block_count, payload, at)
    at += 4 * block_count
    words = struct.unpack_from("<%dI" % weight_words, payload, at)
    out = []
    starts = []
    for i in range(n):
        m, local = divmod(i, 16384)
        first = macros[m][0]
        if local == 0:
            last = macros[m + 1][0] if m + 1 < macro_count else block_count
            starts = [headers[k] & 0x3FFF for k in range(first, last)]
        k = first + bisect.bisect_right(starts, local) - 1
        h, c = headers[k], colors[k]
        offset = h >> 16
        if offset == 0xFFFF:  # bpw 0; bits 14-15 ignored ([LEG-012])
            r10, g12, b10 = c & 0x3FF, (c >> 10) & 0xFFF, c >> 22
            out.append(((r10 * 255 + 511) // 1023, (g12 * 255 + 2047) // 4095,
                        (b10 * 255 + 511) // 1023))  # [LEG-022]
            continue
        bpw = ((h >> 14) & 3) + 1
        w = msb_bits(words, macros[m][1] + offset + (local - (h & 0x3FFF)) * bpw, bpw)
        out.append(lerp(expand565(c & 0xFFFF), expand565(c >> 16), w, bpw))
    return out


def decode_fixed_ia(payload, n):
    bpw, _, block_count = struct.unpack_from("<IIQ", payload, 0)
    starts = struct.unpack_from("<%dI" % block_count, payload, 16)
    endpoints = struct.unpack_from("<%dI" % block_count, payload, 16 + 4 * block_count)
    word_count = (n * bpw + 31) // 32
    words = struct.unpack_from("<%dI" % word_count, payload, 16 + 8 * block_count)
    out = []
    for i in range(n):
        k = bisect.bisect_right(starts, i) - 1
        e = endpoints[k]
        out.append(lerp(expand565(e & 0xFFFF), expand565(e >> 16), msb_bits(words, i * bpw, bpw), bpw))
    return out  # [FIA-010]


def expand_bits(v, k):
    return v if k == 8 else (v << (8 - k)) | (v >> (2 * k - 8))  # [NAT-020]


def decode_native(payload, n):
    bits = payload[0:3]
    page_shift = payload[3]
    block_count, descriptor_bytes, bit_count = struct.unpack_from("<QQQ", payload, 8)
    page_count = (n + (1 << page_shift) - 1) >> page_shift
    desc_at = 32 + 16 * page_count
    stream_at = desc_at + (descriptor_bytes + 7) // 8 * 8
    stream = payload[stream_at:]

    def field(q, k):
        first, last = q // 8, (q + k - 1) // 8
        return (int.from_bytes(stream[first:last + 1], "little") >> (q % 8)) & ((1 << k) - 1)

    def endpoint(q):
        out = []
        for k in bits:
            out.append(expand_bits(field(q, k), k))
            q += k
        return tuple(out), q

    out, pos, q = [], desc_at, 0
    for _ in range(block_count):
        d0 = payload[pos]
        bpw, code = d0 & 7, d0 >> 3
        if code <= 29:
            length, pos = code + 1, pos + 1
        elif code == 30:
            length, pos = 30 + payload[pos + 1], pos + 2
        else:
            length, pos = 286 + payload[pos + 1] + 256 * payload[pos + 2], pos + 3
        if bpw == 7:  # a literal block [NAT-012]: R, G, B of 8 bits a colour
            for _ in range(length):
                out.append((field(q, 8), field(q + 8, 8), field(q + 16, 8)))  # [NAT-023]
                q += 24
            continue
        e0, q = endpoint(q)
        if bpw == 0:
            out += [e0] * length  # [NAT-021]
            continue
        e1, q = endpoint(q)
        d = (1 << bpw) - 1
        for _ in range(length):
            f = (128 * field(q, bpw) + d) // (2 * d)
            out.append(tuple(((64 - f) * a + f * b + 32) >> 6 for a, b in zip(e0, e1)))  # [NAT-022]
            q += bpw
    return out[:n]


CODEC_MODELS = {"legacy-ib": decode_legacy_ib, "fixed-ia": decode_fixed_ia, "native": decode_native}


def decode_coded_stream(data, codec):
    """Every element of stream 0 of a coded stream, or None when there is no
    model (native, or a section or chunk stored with zstd, which the
    standard library cannot decode)."""
    if codec not in CODEC_MODELS:
        return None
    entries = directory(data)
    stream = next((e for e in entries if e["type"] == CODEC_TYPES[codec] and e["param"] == 0), None)
    if not stream or stream["codec"] != 0:
        return None
    section = data[stream["offset"]:stream["end"]]
    channels, channel_type, semantic, chunk_count, n = struct.unpack_from("<IIIIQ", section, 0)
    if chunk_count == 0:
        return CODEC_MODELS[codec](section[32:], n)
    index = next((e for e in entries if e["type"] == SECTION_CHUNK_INDEX and e["param"] == 0), None)
    if not index or index["codec"] != 0:
        return None
    table = data[index["offset"]:index["end"]]
    out = []
    for k in range(chunk_count):
        first, count, offset, stored, decoded, chunk_codec, _, _ = struct.unpack_from(
            "<QQQQQIIQ", table, 16 + 56 * k)
        if chunk_codec != 0:
            return None
        out += CODEC_MODELS[codec](section[offset:offset + stored], count)
    return out
