#!/usr/bin/env python3
"""Writes the man pages of the svdag tool from its own help text.

    make_man_pages.py SVDAG OUTPUT_DIR

svdag(1) comes from `svdag --help` (the commands and the exit codes), and
svdag-COMMAND(1) from `svdag help COMMAND`, which the tool generates from
the same option tables its parser reads (tools/cli_options.c): a page can
only say what the command accepts. Pages of commands this build lacks are
removed, so OUTPUT_DIR holds exactly the build's pages.
"""
import os
import re
import subprocess
import sys


def run(tool, *args):
    return subprocess.run([tool, *args], check=True, capture_output=True, text=True).stdout


def roff_text(text):
    """Escapes a line for roff: backslashes, dashes, and a leading . or '."""
    text = text.replace("\\", "\\e").replace("-", "\\-")
    return "\\&" + text if text.startswith((".", "'")) else text


def header(name, version):
    return [
        f'.TH "{name.upper()}" "1" "" "svdag {version}" "svdag manual"',
        ".SH NAME",
        f"{roff_text(name)}",
    ]


def commands_of(main_help):
    """(name, summary) of the `commands:` block of `svdag --help`."""
    listed, on = [], False
    for line in main_help.splitlines():
        if line.startswith("commands:"):
            on = True
        elif on and not line.strip():
            break
        elif on:
            name, summary = line.strip().split(None, 1)
            listed.append((name, summary))
    return listed


def exit_codes_of(main_help):
    lines = main_help.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("exit codes:"))
    return [line.strip().split(None, 1) for line in lines[start + 1 :] if line.strip()]


# "  --name[ METAVAR][, -q]  text": what cli_options.c prints for a row.
OPTION = re.compile(r"^  (--[a-z0-9-]+(?: [^ ]+)?(?:, -[a-z])?)\s+(.*)$")


def help_body(text):
    """The command's help as roff: the first synopsis under SYNOPSIS, the
    rest under DESCRIPTION and OPTIONS, option lines as tagged paragraphs,
    group titles and later synopses (gpu's subcommands) as subsections."""
    out, section, in_synopsis = [], None, False
    # A help of several synopses (gpu) lists each one's options under it.
    several = sum(line.startswith("usage: ") for line in text.splitlines()) > 1
    for line in text.splitlines():
        if line.startswith("usage: "):
            if section is None:
                out += [".SH SYNOPSIS", ".nf"]
            else:
                out += [f".SS {roff_text(' '.join(line[7:].split()[:3]))}", ".nf"]
            out.append(roff_text(line[7:]))
            in_synopsis, section = True, "synopsis"
            continue
        if in_synopsis and line.startswith(" "):
            out.append(roff_text(line.strip()))
            continue
        if in_synopsis:
            out.append(".fi")
            in_synopsis = False
            if ".SH DESCRIPTION" not in out:
                out.append(".SH DESCRIPTION")
        if not line.strip():
            out.append(".PP")
        elif line == "options:":
            out += [".PP", "Options:"] if several else [".SH OPTIONS"]
            section = "options"
        elif section == "options" and not line.startswith(" ") and line.endswith(":"):
            out.append(f".SS {roff_text(line[:-1])}")
        elif section == "options" and OPTION.match(line):
            match = OPTION.match(line)
            out += [".TP", f"\\fB{roff_text(match.group(1))}\\fR", roff_text(match.group(2))]
        else:
            out.append(roff_text(line.strip()))
    if in_synopsis:
        out.append(".fi")
    return out


def main_page(main_help, version, commands):
    page = header("svdag", version)[:-1] + ["svdag \\- sparse voxel DAG files: build, inspect, convert"]
    page += [".SH SYNOPSIS", ".nf"]
    page += [roff_text(line.replace("usage: ", "").strip()) for line in main_help.splitlines()[:3]]
    page += [".fi", ".SH COMMANDS"]
    for name, summary in commands:
        page += [".TP", f"\\fBsvdag {roff_text(name)}\\fR", roff_text(summary) + f" (\\fBsvdag\\-{roff_text(name)}\\fR(1))"]
    page += [".SH EXIT STATUS"]
    for code, meaning in exit_codes_of(main_help):
        page += [".TP", code, roff_text(meaning)]
    page += [".SH SEE ALSO", ", ".join(f"\\fBsvdag\\-{roff_text(n)}\\fR(1)" for n, _ in commands)]
    return page


def command_page(tool, name, summary, version):
    page = header(f"svdag-{name}", version)
    page[-1] += f" \\- {roff_text(summary)}"
    page += help_body(run(tool, "help", name))
    page += [".SH SEE ALSO", "\\fBsvdag\\fR(1)"]
    return page


def write_page(path, lines):
    """Atomically, so a build that stops half-way leaves no half page."""
    temporary = path + ".tmp"
    with open(temporary, "w", encoding="utf-8") as out:
        out.write("\n".join(lines) + "\n")
    os.replace(temporary, path)


def main():
    tool, folder = sys.argv[1], sys.argv[2]
    os.makedirs(folder, exist_ok=True)
    main_help = run(tool, "--help")
    version = run(tool, "--version").split()[1]
    commands = commands_of(main_help)
    wanted = {"svdag.1"} | {f"svdag-{name}.1" for name, _ in commands}
    for stale in set(os.listdir(folder)) - wanted:
        if stale.endswith(".1"):
            os.remove(os.path.join(folder, stale))
    for name, summary in commands:
        write_page(os.path.join(folder, f"svdag-{name}.1"), command_page(tool, name, summary, version))
    write_page(os.path.join(folder, "svdag.1"), main_page(main_help, version, commands))


if __name__ == "__main__":
    main()
