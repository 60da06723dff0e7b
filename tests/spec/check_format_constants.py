#!/usr/bin/python3
"""Checks libsvdag/src/format.h against the layout tables of
spec/svdag-format.md (Python standard library only).

The spec's tables are found by their `<!-- table: NAME -->` anchors. For
each layout table the rows must be contiguous (offset + size = next
offset) and add up to the structure's size; every field must map to its
format.h macro (or be listed below as not mirrored), and the macro must
hold the spec's offset. Section type ids, feature bits and the constants
of appendix A are compared the same way, and format.h must not define a
section type the spec does not list. A field added to a spec table without
an entry here fails the check, so the mapping cannot silently fall behind.

Exit status: 0 pass, 1 mismatch, 2 usage or parse error.

    check_format_constants.py --spec spec/svdag-format.md --header libsvdag/src/format.h
"""

import argparse
import ast
import operator
import re
import sys

# table -> (field -> macro holding its offset, or None when format.h has no
# macro for it; macro holding the structure's total size, or None when the
# table ends in a variable-length part whose offset is that size instead).
LAYOUTS = {
    "header": ({
        "identifier": None,            # checked with its value below
        "version_major": "SVDAG_HDR_VERSION_MAJOR",
        "version_minor": "SVDAG_HDR_VERSION_MINOR",
        "header_size": "SVDAG_HDR_HEADER_SIZE",
        "file_size": "SVDAG_HDR_FILE_SIZE",
        "directory_offset": "SVDAG_HDR_DIRECTORY_OFFSET",
        "section_count": "SVDAG_HDR_SECTION_COUNT",
        "directory_entry_size": "SVDAG_HDR_ENTRY_SIZE",
        "required_features": "SVDAG_HDR_REQUIRED_FEATURES",
        "directory_checksum": "SVDAG_HDR_DIRECTORY_CHECKSUM",
        "header_checksum": "SVDAG_HDR_HEADER_CHECKSUM",
    }, "SVDAG_HEADER_SIZE"),
    "directory-entry": ({
        "type": "SVDAG_DIR_TYPE",
        "flags": "SVDAG_DIR_FLAGS",
        "offset": "SVDAG_DIR_OFFSET",
        "stored_length": "SVDAG_DIR_STORED_LENGTH",
        "decoded_length": "SVDAG_DIR_DECODED_LENGTH",
        "codec": "SVDAG_DIR_CODEC",
        "param": "SVDAG_DIR_PARAM",
        "checksum": "SVDAG_DIR_CHECKSUM",
    }, "SVDAG_DIR_ENTRY_SIZE"),
    "geometry-info": ({
        "depth": "SVDAG_GI_DEPTH",
        "level_count": "SVDAG_GI_LEVEL_COUNT",
        "counter_mode": "SVDAG_GI_COUNTER_MODE",
        "attribute_mode": "SVDAG_GI_ATTRIBUTE_MODE",
        "voxel_count": "SVDAG_GI_VOXEL_COUNT",
        "attribute_count": "SVDAG_GI_ATTRIBUTE_COUNT",
        "origin": "SVDAG_GI_ORIGIN",
        "part_count": "SVDAG_GI_PART_COUNT",
        "reserved": "SVDAG_GI_RESERVED",
    }, "SVDAG_GEOMETRY_INFO_SIZE"),
    "level-header": ({
        "item_count": None,
        "overflow_count": None,
        "payload": "SVDAG_LEVEL_HEADER_SIZE",
    }, None),
    "overflow-entry": ({
        "word_offset": None,
        "value": None,
    }, "SVDAG_OVERFLOW_ENTRY_SIZE"),
    "part-table-header": ({
        "part_count": None,
        "reserved": None,
        "entries": "SVDAG_PART_TABLE_HEADER_SIZE",
    }, None),
    "part-entry": ({
        "root_level": "SVDAG_PART_ROOT_LEVEL",
        "root": "SVDAG_PART_ROOT",
        "voxel_count": "SVDAG_PART_VOXEL_COUNT",
        "attribute_base": "SVDAG_PART_ATTRIBUTE_BASE",
        "attribute_count": "SVDAG_PART_ATTRIBUTE_COUNT",
        "flags": "SVDAG_PART_FLAGS",
        "reserved": None,
    }, "SVDAG_PART_ENTRY_SIZE"),
    "raw-header": ({
        "channel_count": None,
        "channel_type": None,
        "semantic": None,
        "reserved": None,
        "element_count": None,
        "elements": "SVDAG_RAW_HEADER_SIZE",
    }, None),
    "coded-stream-header": ({
        "channel_count": "SVDAG_CSTR_CHANNEL_COUNT",
        "channel_type": "SVDAG_CSTR_CHANNEL_TYPE",
        "semantic": "SVDAG_CSTR_SEMANTIC",
        "chunk_count": "SVDAG_CSTR_CHUNK_COUNT",
        "element_count": "SVDAG_CSTR_ELEMENT_COUNT",
        "reserved": "SVDAG_CSTR_RESERVED",
        "payloads": "SVDAG_CSTR_HEADER_SIZE",
    }, None),
    "chunk-index-header": ({
        "chunk_count": None,
        "reserved": None,
        "element_count": None,
        "entries": "SVDAG_CHUNK_INDEX_HEADER_SIZE",
    }, None),
    "chunk-entry": ({
        "first_element": "SVDAG_CHUNK_FIRST_ELEMENT",
        "element_count": "SVDAG_CHUNK_ELEMENT_COUNT",
        "offset": "SVDAG_CHUNK_OFFSET",
        "stored_length": "SVDAG_CHUNK_STORED_LENGTH",
        "decoded_length": "SVDAG_CHUNK_DECODED_LENGTH",
        "codec": "SVDAG_CHUNK_CODEC",
        "reserved": None,
        "checksum": "SVDAG_CHUNK_CHECKSUM",
    }, "SVDAG_CHUNK_ENTRY_SIZE"),
    "legacy-ib-payload": ({
        "macro_count": None,
        "block_count": None,
        "weight_word_count": None,
        "arrays": "SVDAG_LEGACY_PAYLOAD_HEADER_SIZE",
    }, None),
    "fixed-ia-payload": ({
        "bits_per_weight": None,
        "reserved": None,
        "block_count": None,
        "arrays": "SVDAG_FIXED_PAYLOAD_HEADER_SIZE",
    }, None),
    "metadata-header": ({
        "entry_count": None,
        "reserved": None,
        "entries": "SVDAG_META_HEADER_SIZE",
    }, None),
}

FEATURES = {
    "geometry": "SVDAG_FEATURE_GEOMETRY",
    "per-pointer counters": "SVDAG_FEATURE_PER_POINTER_COUNTERS",
    "LOD attribute indexing": "SVDAG_FEATURE_LOD_ATTRIBUTES",
    "zstd section codec": "SVDAG_FEATURE_ZSTD",
    "multiple parts": "SVDAG_FEATURE_PARTS",
    "coded geometry": "SVDAG_FEATURE_CODED_GEOMETRY",
}

CONSTANTS = {
    "identifier length": "SVDAG_IDENTIFIER_SIZE",
    "section alignment": "SVDAG_SECTION_ALIGNMENT",
    "required section flag": "SVDAG_SECTION_FLAG_REQUIRED",
    "minimum depth": "SVDAG_MIN_DEPTH",
    "maximum depth": "SVDAG_MAX_DEPTH",
    "per-node counter escape": "SVDAG_NODE_COUNTER_ESCAPE",
    "per-pointer counter escape": "SVDAG_POINTER_COUNTER_ESCAPE",
    "empty part root": "SVDAG_PART_EMPTY_ROOT",
    "maximum metadata key length": "SVDAG_META_MAX_KEY",
    "maximum metadata value length": "SVDAG_META_MAX_VALUE",
    "maximum channel count": "SVDAG_RAW_MAX_CHANNELS",
    "legacy-ib macro block size": "SVDAG_LEGACY_MACRO_SIZE",
    "legacy-ib bpw-0 sentinel": "SVDAG_LEGACY_BPW0_SENTINEL",
    "fixed-ia maximum bits per weight": "SVDAG_FIXED_MAX_BPW",
}

# format.h macros that are not section types although they share the prefix.
SECTION_PREFIX_NON_TYPES = {"SVDAG_SECTION_FLAG_REQUIRED", "SVDAG_SECTION_ALIGNMENT"}

OPERATORS = {ast.LShift: operator.lshift, ast.RShift: operator.rshift, ast.BitOr: operator.or_,
             ast.BitAnd: operator.and_, ast.Add: operator.add, ast.Sub: operator.sub,
             ast.Mult: operator.mul}


class Failure(Exception):
    pass


def evaluate(expression, macros):
    """Value of a C integer constant expression of format.h."""
    text = re.sub(r"\b(0[xX][0-9a-fA-F]+|\d+)[uUlL]+\b", r"\1", expression)

    def value(node):
        if isinstance(node, ast.Constant) and isinstance(node.value, int):
            return node.value
        if isinstance(node, ast.BinOp) and type(node.op) in OPERATORS:
            return OPERATORS[type(node.op)](value(node.left), value(node.right))
        if isinstance(node, ast.Name) and node.id in macros:
            return macros[node.id]
        raise Failure(f"cannot evaluate {expression!r}")

    return value(ast.parse(text, mode="eval").body)


def c_string(literal):
    body = literal.strip()[1:-1]
    out = bytearray()
    i = 0
    while i < len(body):
        if body[i] != "\\":
            out.append(ord(body[i]))
            i += 1
            continue
        c = body[i + 1]
        if c == "x":
            digits = re.match(r"[0-9a-fA-F]+", body[i + 2:]).group(0)
            out.append(int(digits, 16) & 0xFF)
            i += 2 + len(digits)
        else:
            out.append({"r": 13, "n": 10, "t": 9, "0": 0, "\\": 92, '"': 34}[c])
            i += 2
    return bytes(out)


def parse_header(text):
    macros = {}
    for line in text.splitlines():
        match = re.match(r"\s*#\s*define\s+(SVDAG_\w+)\s+(.+?)\s*(/\*.*)?$", line)
        if not match:
            continue
        name, expression = match.group(1), match.group(2)
        macros[name] = (c_string(expression) if expression.startswith('"')
                        else evaluate(expression, macros))
    return macros


def tables(spec_text):
    """Anchored tables: name -> list of rows (lists of cells)."""
    found = {}
    lines = spec_text.splitlines()
    for i, line in enumerate(lines):
        match = re.match(r"<!-- table: ([\w-]+) -->", line.strip())
        if not match:
            continue
        rows = []
        for row in lines[i + 1:]:
            if not row.startswith("|"):
                break
            rows.append([cell.strip() for cell in row.strip().strip("|").split("|")])
        found[match.group(1)] = rows[2:]  # header and |---| rows
    return found


def field_name(cell, known):
    cell = cell.replace("`", "")
    for name in sorted(known, key=len, reverse=True):
        if cell == name or cell.startswith(name + ":") or cell.startswith(name + " "):
            return name
    return None


def number(cell):
    cell = cell.replace("`", "").strip()
    match = re.match(r"^(0x[0-9A-Fa-f]+|\d+)", cell)
    if not match:
        return None
    return int(match.group(1), 0)


def check(spec_text, macros, problems):
    found = tables(spec_text)

    def macro(name):
        if name not in macros:
            problems.append(f"format.h does not define {name}")
            return None
        return macros[name]

    def expect(what, spec_value, name):
        value = macro(name)
        if value is not None and value != spec_value:
            problems.append(f"{what}: spec {spec_value}, format.h {name} = {value}")

    for table, (fields, total) in LAYOUTS.items():
        rows = found.get(table)
        if not rows:
            problems.append(f"spec has no table '{table}'")
            continue
        position = 0
        end = None
        seen = set()
        for row in rows:
            offset, size = number(row[0]), number(row[1])
            name = field_name(row[2], fields)
            if name is None:
                problems.append(f"table '{table}': field '{row[2]}' is not mapped in "
                                "check_format_constants.py")
                continue
            seen.add(name)
            if offset is None:
                problems.append(f"table '{table}': field {name} has offset '{row[0]}'")
                continue
            if offset != position:
                problems.append(f"table '{table}': {name} at offset {offset}, "
                                f"the rows before end at {position}")
            if fields[name]:
                expect(f"{table}.{name} offset", offset, fields[name])
            if size is None or not row[1].strip().isdigit():
                end = offset  # a variable-length part ends the fixed layout
                break
            position = offset + size
        for name in fields:
            if name not in seen:
                problems.append(f"table '{table}': no row for {name}")
        if total:
            expect(f"{table} size", position if end is None else end, total)

    header = {row[2]: row for row in found.get("header", [])}
    if "identifier" in header:
        spec_bytes = bytes(int(b, 16) for b in re.findall(r"\b[0-9A-Fa-f]{2}\b",
                                                           header["identifier"][3].split("(")[0]))
        expect("identifier length", len(spec_bytes), "SVDAG_IDENTIFIER_SIZE")
        if macros.get("SVDAG_IDENTIFIER") != spec_bytes:
            problems.append(f"identifier: spec {spec_bytes!r}, format.h "
                            f"{macros.get('SVDAG_IDENTIFIER')!r}")
    for name, value_macro in (("header_size", "SVDAG_HEADER_SIZE"),
                              ("directory_offset", "SVDAG_HEADER_SIZE"),
                              ("directory_entry_size", "SVDAG_DIR_ENTRY_SIZE")):
        if name in header:
            expect(f"header {name} value", number(header[name][3]), value_macro)

    known_bits = 0
    for row in found.get("features", []):
        if not re.fullmatch(r"\d+", row[0]):
            continue  # the reserved range
        feature = next((m for text, m in FEATURES.items() if row[1].startswith(text)), None)
        if feature is None:
            problems.append(f"feature bit {row[0]} '{row[1]}' is not mapped")
            continue
        expect(f"feature '{row[1]}'", 1 << int(row[0]), feature)
        known_bits |= 1 << int(row[0])
    expect("known feature bits", known_bits, "SVDAG_FEATURES_KNOWN")

    listed = set()
    for row in found.get("section-types", []):
        match = re.fullmatch(r"`([a-z-]+)`", row[1])
        if not match:
            continue  # reserved and private rows
        name = "SVDAG_SECTION_" + match.group(1).upper().replace("-", "_")
        listed.add(name)
        expect(f"section type {match.group(1)}", int(row[0], 16), name)
    for name in macros:
        if (name.startswith("SVDAG_SECTION_") and name not in SECTION_PREFIX_NON_TYPES
                and name not in listed):
            problems.append(f"format.h defines {name}, which the spec's section types lack")

    constants = found.get("constants", [])
    if not constants:
        problems.append("spec has no table 'constants'")
    seen = set()
    for row in constants:
        name = CONSTANTS.get(row[0])
        if name is None:
            problems.append(f"constant '{row[0]}' is not mapped")
            continue
        seen.add(row[0])
        expect(f"constant '{row[0]}'", number(row[1]), name)
    for text in CONSTANTS:
        if text not in seen:
            problems.append(f"spec's constants table has no row '{text}'")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", required=True)
    parser.add_argument("--header", required=True)
    args = parser.parse_args()
    try:
        with open(args.spec, encoding="utf-8") as f:
            spec_text = f.read()
        with open(args.header, encoding="utf-8") as f:
            macros = parse_header(f.read())
    except (OSError, Failure, SyntaxError) as e:
        print(f"check_format_constants: {e}", file=sys.stderr)
        return 2
    problems = []
    check(spec_text, macros, problems)
    for p in problems:
        print(p)
    print(f"{len(macros)} format.h constants against the spec: "
          f"{'FAIL (%d problems)' % len(problems) if problems else 'ok'}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
