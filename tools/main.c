/*
 * svdag - command-line tool for .svdag sparse voxel DAG files.
 *
 * SYNOPSIS
 *   svdag <command> [arguments]
 *   svdag --help | --version
 *   svdag help <command>
 *
 * Each command lives in its own cmd_<name>.c, which begins with its manual.
 * This file only dispatches and prints the global help.
 */
#include <stdio.h>
#include <string.h>

#include "cli_commands.h"
#include "cli_common.h"
#include "svdag.h"

typedef struct command {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} command;

static const command commands[] = {
    {"info", cmd_info, "describe a file: header, sections, geometry, levels, metadata"},
    {"validate", cmd_validate, "check files against the format specification"},
    {"build", cmd_build, "build a file from a .vox model or a point list"},
    {"extract", cmd_extract, "write a file's voxels (and colors) as a point list"},
    {"demo", cmd_demo, "write a procedural demonstration scene"},
    {"encode", cmd_encode, "re-encode a file's color streams with another codec"},
    {"compare", cmd_compare, "PSNR and maximum error between the colors of two files"},
#ifdef SVDAG_TOOL_HAVE_VOXELIZE
    {"voxelize", cmd_voxelize, "voxelize a textured mesh or a colored point cloud"},
#endif
    {"render", cmd_render, "ray cast a view of the colored voxels to a PNG"},
#ifdef SVDAG_TOOL_HAVE_SG
    {"bake-sg", cmd_bake_sg, "bake a mesh's light field under an environment and fit SG lobes"},
    {"fit-sg", cmd_fit_sg, "fit SG lobes (or a baseline basis) to a baked light field"},
    {"render-sg", cmd_render_sg, "ray cast voxels shaded with their SG lobes, or a reference"},
#endif
#ifdef SVDAG_TOOL_HAVE_CONVERT
    {"convert", cmd_convert, "convert between .svdag and OpenVDB/NanoVDB files"},
#endif
#ifdef SVDAG_TOOL_HAVE_GPU
    {"gpu", cmd_gpu, "run the GPU decoders through Vulkan"},
#endif
};

/* The commands of the parts this build left out, because their packages
 * were missing or their option was off when it was configured: they say
 * what to install rather than being unknown. The package lists come from
 * cmake/SvdagDependencies.cmake (SVDAG_PART_PACKAGES_*). */
typedef struct absent_command {
    const char *name;
    const char *part;
    const char *packages;
} absent_command;

static const absent_command absent_commands[] = {
#ifndef SVDAG_TOOL_HAVE_VOXELIZE
    {"voxelize", "the mesh importer", SVDAG_TOOL_PACKAGES_MESH},
#endif
#ifndef SVDAG_TOOL_HAVE_SG
    {"bake-sg", "the light-field baker", SVDAG_TOOL_PACKAGES_SG},
    {"fit-sg", "the light-field baker", SVDAG_TOOL_PACKAGES_SG},
    {"render-sg", "the light-field baker", SVDAG_TOOL_PACKAGES_SG},
#endif
#ifndef SVDAG_TOOL_HAVE_CONVERT
    {"convert", "the OpenVDB converter", SVDAG_TOOL_PACKAGES_OPENVDB},
#endif
#ifndef SVDAG_TOOL_HAVE_GPU
    {"gpu", "the Vulkan decoders", SVDAG_TOOL_PACKAGES_GPU},
#endif
    {NULL, NULL, NULL} /* ISO C has no empty initializer list */
};

static void print_help(FILE *out) {
    fputs("usage: svdag <command> [arguments]\n"
          "       svdag --help | --version\n"
          "       svdag help <command>\n"
          "\n"
          "commands:\n",
          out);
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; ++i)
        fprintf(out, "  %-10s %s\n", commands[i].name, commands[i].summary);
    fputs("\n"
          "Run 'svdag <command> --help' for a command's options.\n"
          "\n"
          "exit codes:\n"
          "  0  success\n"
          "  1  usage error (bad command line)\n"
          "  2  I/O error (cannot open, read or write a file)\n"
          "  3  invalid file (validation failed, malformed input)\n"
          "  4  runtime error (out of memory, data does not fit, ...)\n"
          "  5  unsupported (version, feature or codec this build lacks)\n"
          "  6  bound missed (encode: written, but colours exceed --error)\n"
          "  7  difference (reserved for comparisons)\n"
          "  8  not built (the command's part was left out of this build)\n",
          out);
    if (absent_commands[0].name) {
        /* One line per part, naming its commands: "  <part>: <commands>
         * (<packages>)" (not indented like a command of this build). */
        fputs("\nnot in this build (install the packages and rebuild svdag):\n", out);
        for (const absent_command *a = absent_commands; a->name; ++a) {
            int first = a == absent_commands || strcmp(a[-1].part, a->part) != 0;
            int last = !a[1].name || strcmp(a[1].part, a->part) != 0;
            if (first)
                fprintf(out, "  %s: %s", a->part, a->name);
            else
                fprintf(out, ", %s", a->name);
            if (last) fprintf(out, " (%s)\n", a->packages);
        }
    }
}

static const absent_command *find_absent_command(const char *name) {
    for (const absent_command *a = absent_commands; a->name; ++a)
        if (strcmp(a->name, name) == 0) return a;
    return NULL;
}

static int report_absent(const absent_command *absent) {
    fprintf(stderr, "svdag %s: svdag was built without %s (install %s and rebuild)\n", absent->name,
            absent->part, absent->packages);
    return CLI_EXIT_NOT_BUILT;
}

static const command *find_command(const char *name) {
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; ++i)
        if (strcmp(commands[i].name, name) == 0) return &commands[i];
    return NULL;
}

int main(int argc, char **argv) {
    const command *found;
    if (argc < 2) {
        print_help(stderr);
        return CLI_EXIT_USAGE;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) {
        print_help(stdout);
        return CLI_EXIT_OK;
    }
    if (strcmp(argv[1], "--version") == 0) {
        printf("svdag %s (format %d.%d)\n", svdag_version_string(), SVDAG_VERSION_MAJOR,
               SVDAG_VERSION_MINOR);
        return CLI_EXIT_OK;
    }
    if (strcmp(argv[1], "help") == 0) {
        char help_flag[] = "--help";
        char *help_argv[3];
        if (argc < 3) {
            print_help(stdout);
            return CLI_EXIT_OK;
        }
        found = find_command(argv[2]);
        if (!found && find_absent_command(argv[2]))
            return report_absent(find_absent_command(argv[2]));
        if (!found) {
            fprintf(stderr, "svdag: unknown command '%s'; run 'svdag --help'\n", argv[2]);
            return CLI_EXIT_USAGE;
        }
        help_argv[0] = argv[2];
        help_argv[1] = help_flag;
        help_argv[2] = NULL;
        return found->run(2, help_argv);
    }
    found = find_command(argv[1]);
    if (!found && find_absent_command(argv[1])) return report_absent(find_absent_command(argv[1]));
    if (!found) {
        fprintf(stderr, "svdag: unknown command '%s'; run 'svdag --help'\n", argv[1]);
        return CLI_EXIT_USAGE;
    }
    return found->run(argc - 1, argv + 1);
}
