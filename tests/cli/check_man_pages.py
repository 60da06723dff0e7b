#!/usr/bin/env python3
"""The installed man pages match the tool: svdag(1) and one page per
command exist under MANDIR of an install, each names every option the
command's --help names, and groff reads them without a warning.

    check_man_pages.py SVDAG CMAKE BUILD_DIR MANDIR WORK
"""
import os
import re
import shutil
import subprocess
import sys

tool, cmake, build, mandir, work = sys.argv[1:6]
prefix = os.path.join(work, "prefix")
shutil.rmtree(work, ignore_errors=True)
subprocess.run([cmake, "--install", build, "--prefix", prefix, "--component", "man"], check=True,
               stdout=subprocess.DEVNULL)
pages = os.path.join(prefix, mandir)
failures = []


def run(*args):
    return subprocess.run([tool, *args], check=True, capture_output=True, text=True).stdout


def page_text(name):
    path = os.path.join(pages, name)
    if not os.path.isfile(path):
        failures.append(f"{name} is not installed in {pages}")
        return None
    text = open(path, encoding="utf-8").read()
    if shutil.which("groff"):
        warnings = subprocess.run(["groff", "-man", "-Tutf8", "-ww", "-z", path],
                                  capture_output=True, text=True).stderr
        if warnings.strip():
            failures.append(f"{name}: groff: {warnings.strip()}")
    # The words as a reader sees them: roff escapes and fonts undone.
    return re.sub(r"\\f[BIRP]|\\&", "", text).replace("\\-", "-").replace("\\e", "\\")


main_help = run("--help")
commands = []
on = False
for line in main_help.splitlines():
    if line.startswith("commands:"):
        on = True
    elif on and not line.strip():
        break
    elif on:
        commands.append(line.split()[0])
if len(commands) < 5:
    failures.append(f"svdag --help lists only {commands}")
main_page = page_text("svdag.1")
for command in commands:
    if main_page is not None and f"svdag {command}" not in main_page:
        failures.append(f"svdag.1 does not name the command {command}")
    page = page_text(f"svdag-{command}.1")
    if page is None:
        continue
    options = set(re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", run("help", command)))
    if not options and command != "gpu":
        failures.append(f"svdag help {command} names no option")
    for option in sorted(options):
        if not re.search(r"(?<![\w-])" + re.escape(option) + r"(?![\w-])", page):
            failures.append(f"svdag-{command}.1 does not name {option}")
for failure in failures:
    print("FAIL:", failure)
print(f"man pages: {len(commands) + 1} checked" if not failures else f"{len(failures)} failure(s)")
sys.exit(1 if failures else 0)
