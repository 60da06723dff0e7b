/*
 * svdag info - describe a .svdag file
 *
 * SYNOPSIS
 *   svdag info FILE [--format text|json]
 *
 * DESCRIPTION
 *   Opens FILE with full validation and prints what it holds: format version,
 *   file size and required features; the section directory (type, flags,
 *   offset, stored and decoded length, codec, param, checksum); the geometry
 *   (depth, resolution, counter mode, attribute mode, voxel and attribute
 *   counts, origin); per level the node, word and overflow-entry counts and
 *   bytes; the parts; the attribute streams (layout, codec, bytes stored
 *   and bits per element, chunks); the metadata entries; and the
 *   bits per voxel of the whole file (8 * file size / voxels), of the
 *   geometry sections as stored (geometry-level or, in the transport form,
 *   geometry-coded; never more than the file's) and of
 *   the geometry levels decoded (node and leaf words; more than the file's
 *   when zstd compresses them well).
 *
 * OPTIONS
 *   --format text|json   text (default) for people; json for scripts: one
 *                        object whose 64-bit checksums are hex strings.
 *
 * EXIT STATUS
 *   0 printed; 1 usage; 2 cannot read FILE; 3 FILE is invalid;
 *   5 FILE needs a version, feature or codec this build lacks.
 */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "cli_commands.h"
#include "cli_common.h"
#include "cli_options.h"
#include "svdag.h"

static const char *const feature_names[] = {
    "geometry", "per-pointer-counters", "lod-attributes", "zstd", "multi-part", "coded-geometry",
};
#define FEATURE_NAME_COUNT (sizeof feature_names / sizeof feature_names[0])

typedef struct info_options {
    int json;
    svdag_read_options read_options; /* --max-memory */
} info_options;

static const cli_option info_rows[] = {
    CLI_OPTION_FORMAT(info_options, json),
    CLI_OPTION_MAX_MEMORY(info_options, read_options),
    {0},
};

static const cli_command_spec info_spec = {
    .name = "info",
    .arguments = "FILE",
    .description = "Describes FILE: header, section directory, geometry, levels, parts,\n"
                   "attribute streams, metadata and bits per voxel.",
    .min_positionals = 1,
    .max_positionals = 1,
    .missing = "missing FILE",
};

/* A query on an open, validated reader should not fail; if it does, say
 * so rather than print a partial report as if it were whole. */
static int query_failed(const char *path, svdag_result result) {
    cli_error_result("info", path, result, NULL);
    return cli_exit_code_for_result(result);
}

/* Bits in the file per element of a stream: its section(s), chunk index
 * and headers included, so raw RGB8 reads a little above 24. */
static double stream_bits_per_element(const svdag_attribute_stream_info *stream) {
    return stream->element_count
               ? 8.0 * (double)stream->stored_bytes / (double)stream->element_count
               : 0.0;
}

typedef struct info_report {
    const char *path;
    const svdag_reader *reader;
    svdag_info info;
    uint64_t dag_bytes;             /* node and leaf words of all levels, decoded */
    uint64_t geometry_stored_bytes; /* the geometry-level sections as stored */
    uint32_t metadata_count;
} info_report;

static void print_features_text(uint64_t features) {
    int first = 1;
    printf("required features: 0x%" PRIx64 " (", features);
    for (unsigned bit = 0; bit < 64; ++bit) {
        if (!(features >> bit & 1u)) continue;
        if (!first) fputs(", ", stdout);
        first = 0;
        if (bit < FEATURE_NAME_COUNT)
            fputs(feature_names[bit], stdout);
        else
            printf("bit %u", bit);
    }
    fputs(first ? "none)\n" : ")\n", stdout);
}

static int print_text(const info_report *report) {
    const svdag_info *info = &report->info;
    const svdag_reader *reader = report->reader;
    uint32_t metadata_count = report->metadata_count;

    printf("file: ");
    cli_text_escaped(stdout, report->path, strlen(report->path));
    printf("\nformat version: %u.%u\n", (unsigned)info->format_version_major,
           (unsigned)info->format_version_minor);
    printf("file size: %" PRIu64 " bytes\n", info->file_size);
    print_features_text(info->required_features);

    printf("\nsections: %u\n", (unsigned)info->section_count);
    printf("  %3s  %-16s %-8s %10s %12s %12s %-5s %5s  %s\n", "#", "type", "flags", "offset",
           "stored", "decoded", "codec", "param", "checksum");
    for (uint32_t i = 0; i < info->section_count; ++i) {
        svdag_section_info section = {.struct_size = sizeof section};
        svdag_result r = svdag_reader_section(reader, i, &section);
        if (r != SVDAG_OK) return query_failed(report->path, r);
        printf("  %3u  %-16s %-8s %10" PRIu64 " %12" PRIu64 " %12" PRIu64 " %-5s %5u  %016" PRIx64
               "\n",
               (unsigned)i, section.type_name ? section.type_name : "unknown",
               (section.flags & 1u) ? "required" : "optional", section.offset,
               section.stored_length, section.decoded_length, cli_codec_name(section.codec),
               (unsigned)section.param, section.checksum);
    }

    printf("\ngeometry:\n");
    printf("  depth: %u (%" PRIu64 "^3 voxels)\n", (unsigned)info->depth,
           info->depth < 64 ? (uint64_t)1 << info->depth : 0);
    printf("  counter mode: %s\n", cli_counter_mode_name(info->counters));
    printf("  attribute mode: %s\n", cli_attribute_mode_name(info->attribute_mode));
    printf("  voxels: %" PRIu64 "\n", info->voxel_count);
    printf("  attributes: %" PRIu64 "\n", info->attribute_count);
    printf("  origin: %ld %ld %ld\n", (long)info->origin[0], (long)info->origin[1],
           (long)info->origin[2]);

    printf("\nlevels: %u\n", (unsigned)info->level_count);
    printf("  %5s  %12s %12s %10s %14s\n", "level", "nodes", "words", "overflow", "bytes");
    for (uint32_t level = 0; level < info->level_count; ++level) {
        svdag_level_info li = {.struct_size = sizeof li};
        svdag_result r = svdag_reader_level(reader, level, &li);
        if (r != SVDAG_OK) return query_failed(report->path, r);
        printf("  %5u  %12" PRIu64 " %12" PRIu64 " %10" PRIu64 " %14" PRIu64 "%s\n",
               (unsigned)level, li.node_count, li.word_count, li.overflow_count, li.bytes,
               level + 1 == info->level_count ? "  (leaf level)" : "");
    }

    printf("\nparts: %u\n", (unsigned)info->part_count);
    printf("  %5s  %10s %5s %10s %14s %14s %14s\n", "part", "root level", "depth", "root", "voxels",
           "attr base", "attr count");
    for (uint32_t p = 0; p < info->part_count; ++p) {
        svdag_part_info part = {.struct_size = sizeof part};
        svdag_result r = svdag_reader_part(reader, p, &part);
        if (r != SVDAG_OK) return query_failed(report->path, r);
        printf("  %5u  %10u %5u %10" PRIu32 " %14" PRIu64 " %14" PRIu64 " %14" PRIu64 "\n",
               (unsigned)p, (unsigned)part.root_level, (unsigned)part.depth, part.root,
               part.voxel_count, part.attribute_base, part.attribute_count);
    }

    printf("\nattribute streams: %u\n", (unsigned)info->attribute_stream_count);
    for (uint32_t s = 0; s < info->attribute_stream_count; ++s) {
        svdag_attribute_stream_info stream = {.struct_size = sizeof stream};
        svdag_result r = svdag_reader_attribute_stream(reader, s, &stream);
        if (r != SVDAG_OK) return query_failed(report->path, r);
        printf("  stream %u: %u x %s, %s, %" PRIu64 " elements of %u bytes\n",
               (unsigned)stream.stream, (unsigned)stream.channel_count,
               cli_channel_type_name(stream.channel_type), cli_semantic_name(stream.semantic),
               stream.element_count, (unsigned)stream.element_size);
        printf("    codec %s%s, %" PRIu64 " bytes stored, %.3f bits per element",
               svdag_color_codec_name(stream.color_codec),
               stream.decodable ? "" : " (not decodable by this build)", stream.stored_bytes,
               stream_bits_per_element(&stream));
        if (stream.chunk_count > 1) printf(", %" PRIu64 " chunks", stream.chunk_count);
        putchar('\n');
    }

    printf("\nmetadata: %u\n", (unsigned)metadata_count);
    for (uint32_t m = 0; m < metadata_count; ++m) {
        const char *key, *value;
        size_t key_length, value_length;
        svdag_result r =
            svdag_reader_metadata_entry(reader, m, &key, &key_length, &value, &value_length);
        if (r != SVDAG_OK) return query_failed(report->path, r);
        fputs("  ", stdout);
        cli_text_escaped(stdout, key, key_length);
        fputs(": ", stdout);
        cli_text_escaped(stdout, value, value_length);
        fputc('\n', stdout);
    }

    printf("\nbits per voxel: ");
    if (info->voxel_count == 0)
        printf("n/a (no voxels)\n");
    else
        /* The stored figure is a part of the file, so never above it; the
         * decoded one (what a reader holds) can be, when zstd is on. */
        printf("%.4f (whole file), %.4f (geometry as stored), "
               "%.4f (geometry levels decoded)\n",
               8.0 * (double)info->file_size / (double)info->voxel_count,
               8.0 * (double)report->geometry_stored_bytes / (double)info->voxel_count,
               8.0 * (double)report->dag_bytes / (double)info->voxel_count);
    return CLI_EXIT_OK;
}

static int print_json(const info_report *report) {
    const svdag_info *info = &report->info;
    const svdag_reader *reader = report->reader;
    uint32_t metadata_count = report->metadata_count;
    int first;

    fputs("{\n  \"file\": ", stdout);
    cli_json_cstring(stdout, report->path);
    printf(",\n  \"version\": {\"major\": %u, \"minor\": %u},\n",
           (unsigned)info->format_version_major, (unsigned)info->format_version_minor);
    printf("  \"file_size\": %" PRIu64 ",\n", info->file_size);
    printf("  \"required_features\": {\"bits\": %" PRIu64 ", \"names\": [",
           info->required_features);
    first = 1;
    for (unsigned bit = 0; bit < 64; ++bit) {
        if (!(info->required_features >> bit & 1u)) continue;
        if (!first) fputs(", ", stdout);
        first = 0;
        if (bit < FEATURE_NAME_COUNT)
            printf("\"%s\"", feature_names[bit]);
        else
            printf("\"bit-%u\"", bit);
    }
    fputs("]},\n", stdout);

    fputs("  \"sections\": [", stdout);
    for (uint32_t i = 0; i < info->section_count; ++i) {
        svdag_section_info section = {.struct_size = sizeof section};
        svdag_result r = svdag_reader_section(reader, i, &section);
        if (r != SVDAG_OK) return query_failed(report->path, r);
        printf("%s\n    {\"index\": %u, \"type\": %u, \"type_name\": ", i ? "," : "", (unsigned)i,
               (unsigned)section.type);
        cli_json_cstring(stdout, section.type_name ? section.type_name : "unknown");
        printf(", \"flags\": %u, \"required\": %s, \"offset\": %" PRIu64
               ", \"stored_length\": %" PRIu64 ", \"decoded_length\": %" PRIu64
               ", \"codec\": \"%s\", \"param\": %u, \"checksum\": \"%016" PRIx64 "\"}",
               (unsigned)section.flags, (section.flags & 1u) ? "true" : "false", section.offset,
               section.stored_length, section.decoded_length, cli_codec_name(section.codec),
               (unsigned)section.param, section.checksum);
    }
    fputs(info->section_count ? "\n  ],\n" : "],\n", stdout);

    printf("  \"geometry\": {\"depth\": %u, \"resolution\": %" PRIu64
           ", \"level_count\": %u, \"counter_mode\": \"%s\", \"attribute_mode\": \"%s\", "
           "\"voxel_count\": %" PRIu64 ", \"attribute_count\": %" PRIu64
           ", \"origin\": [%ld, %ld, %ld]},\n",
           (unsigned)info->depth, info->depth < 64 ? (uint64_t)1 << info->depth : 0,
           (unsigned)info->level_count, cli_counter_mode_name(info->counters),
           cli_attribute_mode_name(info->attribute_mode), info->voxel_count, info->attribute_count,
           (long)info->origin[0], (long)info->origin[1], (long)info->origin[2]);

    fputs("  \"levels\": [", stdout);
    for (uint32_t level = 0; level < info->level_count; ++level) {
        svdag_level_info li = {.struct_size = sizeof li};
        svdag_result r = svdag_reader_level(reader, level, &li);
        if (r != SVDAG_OK) return query_failed(report->path, r);
        printf("%s\n    {\"level\": %u, \"leaf\": %s, \"nodes\": %" PRIu64 ", \"words\": %" PRIu64
               ", \"overflow_entries\": %" PRIu64 ", \"bytes\": %" PRIu64 "}",
               level ? "," : "", (unsigned)level, level + 1 == info->level_count ? "true" : "false",
               li.node_count, li.word_count, li.overflow_count, li.bytes);
    }
    fputs(info->level_count ? "\n  ],\n" : "],\n", stdout);

    fputs("  \"parts\": [", stdout);
    for (uint32_t p = 0; p < info->part_count; ++p) {
        svdag_part_info part = {.struct_size = sizeof part};
        svdag_result r = svdag_reader_part(reader, p, &part);
        if (r != SVDAG_OK) return query_failed(report->path, r);
        printf("%s\n    {\"part\": %u, \"root_level\": %u, \"depth\": %u, \"root\": %" PRIu32
               ", \"voxel_count\": %" PRIu64 ", \"attribute_base\": %" PRIu64
               ", \"attribute_count\": %" PRIu64 "}",
               p ? "," : "", (unsigned)p, (unsigned)part.root_level, (unsigned)part.depth,
               part.root, part.voxel_count, part.attribute_base, part.attribute_count);
    }
    fputs(info->part_count ? "\n  ],\n" : "],\n", stdout);

    fputs("  \"attribute_streams\": [", stdout);
    for (uint32_t s = 0; s < info->attribute_stream_count; ++s) {
        svdag_attribute_stream_info stream = {.struct_size = sizeof stream};
        svdag_result r = svdag_reader_attribute_stream(reader, s, &stream);
        if (r != SVDAG_OK) return query_failed(report->path, r);
        printf("%s\n    {\"stream\": %u, \"channel_count\": %u, \"channel_type\": \"%s\", "
               "\"semantic\": \"%s\", \"element_count\": %" PRIu64 ", \"element_size\": %u, "
               "\"codec\": \"%s\", \"decodable\": %s, \"stored_bytes\": %" PRIu64
               ", \"bits_per_element\": %.4f, \"chunk_count\": %" PRIu64 "}",
               s ? "," : "", (unsigned)stream.stream, (unsigned)stream.channel_count,
               cli_channel_type_name(stream.channel_type), cli_semantic_name(stream.semantic),
               stream.element_count, (unsigned)stream.element_size,
               svdag_color_codec_name(stream.color_codec), stream.decodable ? "true" : "false",
               stream.stored_bytes, stream_bits_per_element(&stream), stream.chunk_count);
    }
    fputs(info->attribute_stream_count ? "\n  ],\n" : "],\n", stdout);

    /* Keys are unique ([META-003]), so an object loses nothing. */
    fputs("  \"metadata\": {", stdout);
    for (uint32_t m = 0; m < metadata_count; ++m) {
        const char *key, *value;
        size_t key_length, value_length;
        svdag_result r =
            svdag_reader_metadata_entry(reader, m, &key, &key_length, &value, &value_length);
        if (r != SVDAG_OK) return query_failed(report->path, r);
        fputs(m ? ",\n    " : "\n    ", stdout);
        cli_json_string(stdout, key, key_length);
        fputs(": ", stdout);
        cli_json_string(stdout, value, value_length);
    }
    fputs(metadata_count ? "\n  },\n" : "},\n", stdout);

    if (info->voxel_count == 0)
        fputs("  \"bits_per_voxel\": null,\n  \"geometry_stored_bits_per_voxel\": null,\n"
              "  \"dag_bits_per_voxel\": null\n}\n",
              stdout);
    else
        printf("  \"bits_per_voxel\": %.6f,\n  \"geometry_stored_bits_per_voxel\": %.6f,\n"
               "  \"dag_bits_per_voxel\": %.6f\n}\n",
               8.0 * (double)info->file_size / (double)info->voxel_count,
               8.0 * (double)report->geometry_stored_bytes / (double)info->voxel_count,
               8.0 * (double)report->dag_bytes / (double)info->voxel_count);
    return CLI_EXIT_OK;
}

int cmd_info(int argc, char **argv) {
    const char *path = NULL;
    const char *format = "text";
    info_report report;
    svdag_reader *reader = NULL;
    svdag_error error;
    svdag_result r;
    int status;
    svdag_read_options read_options = {.struct_size = sizeof read_options};

    info_options options = {.read_options = {.struct_size = sizeof options.read_options}};
    const cli_option_group groups[] = {{info_rows, &options, NULL}};
    status = cli_options_parse(&info_spec, groups, 1, argc, argv, &path, NULL);
    if (status != 0) return status < 0 ? CLI_EXIT_OK : status;
    read_options = options.read_options;
    if (options.json) format = "json";

    memset(&error, 0, sizeof error);
    r = svdag_reader_open_file(path, &read_options, &reader, &error);
    if (r != SVDAG_OK) {
        cli_error_result("info", path, r, &error);
        return cli_exit_code_for_result(r);
    }
    memset(&report, 0, sizeof report);
    report.path = path;
    report.reader = reader;
    report.info.struct_size = sizeof report.info;
    r = svdag_reader_info(reader, &report.info);
    /* The metadata and the streams are decoded here, on first use, before
     * anything is printed: a broken one, or one above the memory bound
     * (--max-memory), is reported with its rule (svdag_reader_validate
     * gives the detail) instead of a partial report. */
    if (r == SVDAG_OK) r = svdag_reader_metadata_count(reader, &report.metadata_count);
    for (uint32_t s = 0; r == SVDAG_OK && s < report.info.attribute_stream_count; ++s) {
        svdag_attribute_stream_info stream = {.struct_size = sizeof stream};
        r = svdag_reader_attribute_stream(reader, s, &stream);
    }
    if (r != SVDAG_OK) svdag_reader_validate(reader, &error);
    if (r != SVDAG_OK) {
        cli_error_result("info", path, r, error.result == r ? &error : NULL);
        svdag_reader_close(reader);
        return cli_exit_code_for_result(r);
    }
    for (uint32_t level = 0; level < report.info.level_count; ++level) {
        svdag_level_info li = {.struct_size = sizeof li};
        /* Node and leaf words only, as svdag_build_stats.dag_bytes counts
         * them: section headers and overflow tables are not the DAG. */
        if (svdag_reader_level(reader, level, &li) == SVDAG_OK)
            report.dag_bytes += 4 * li.word_count;
    }
    for (uint32_t i = 0; i < report.info.section_count; ++i) {
        svdag_section_info section = {.struct_size = sizeof section};
        /* Either form of the geometry: DAG levels or the coded transport
         * form (spec 7.5). */
        if (svdag_reader_section(reader, i, &section) == SVDAG_OK && section.type_name &&
            (strcmp(section.type_name, "geometry-level") == 0 ||
             strcmp(section.type_name, "geometry-coded") == 0))
            report.geometry_stored_bytes += section.stored_length;
    }
    status = strcmp(format, "json") == 0 ? print_json(&report) : print_text(&report);
    svdag_reader_close(reader);
    if (status == CLI_EXIT_OK && (fflush(stdout) != 0 || ferror(stdout))) {
        cli_error("info", NULL, "cannot write to standard output");
        return CLI_EXIT_IO;
    }
    return status;
}
