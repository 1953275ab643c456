#!/usr/bin/env bash
# Checks that every citation in the repository points to a section that exists:
#   "REFERENCE n.m" (or "REFERENCE n-m") -> a "## n." / "### n.m" heading of docs/reference.md,
#   "ARCHITECTURE n"                     -> a "## n." heading of docs/architecture.md,
#   docs/design.md, "Name"               -> a "## Name" heading of docs/design.md.
# Prints each broken citation with its file and line; exits 1 if there is any. Run by scripts/test.sh.
set -euo pipefail
cd "$(dirname "$0")/.."

python3 - <<'EOF'
import re
import subprocess
import sys

files = subprocess.run(
    ["git", "ls-files", "--cached", "--others", "--exclude-standard"],
    check=True, capture_output=True, text=True,
).stdout.split()
files = [f for f in files if re.search(r"\.(rs|md|sh|toml|py|x)$", f) or f.startswith(".ci/")]
files = [f for f in files if f != "scripts/check_citations.sh"]


def headings(path, pattern):
    found = set()
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = re.match(pattern, line)
            if m:
                found.add(m.group(1).strip())
    return found


reference = headings("docs/reference.md", r"^#{2,3} ([0-9]+(?:\.[0-9]+)?)\.? ")
architecture = headings("docs/architecture.md", r"^## ([0-9]+)\. ")
design = headings("docs/design.md", r"^## (.+)$")

broken = []
count = 0
for path in files:
    try:
        text = open(path, encoding="utf-8").read()
    except (UnicodeDecodeError, FileNotFoundError, IsADirectoryError):
        continue
    for n, line in enumerate(text.splitlines(), 1):
        for m in re.finditer(r"REFERENCE ([0-9]+(?:\.[0-9]+)?)(?:-([0-9]+(?:\.[0-9]+)?))?", line):
            for section in filter(None, m.groups()):
                count += 1
                if section not in reference:
                    broken.append(f"{path}:{n}: REFERENCE {section} is not a section of docs/reference.md")
        for m in re.finditer(r"ARCHITECTURE ([0-9]+)", line):
            count += 1
            if m.group(1) not in architecture:
                broken.append(f"{path}:{n}: ARCHITECTURE {m.group(1)} is not a section of docs/architecture.md")
        for m in re.finditer(r'docs/design\.md`?,? "([^"]+)"', line):
            count += 1
            if m.group(1) not in design:
                broken.append(f'{path}:{n}: "{m.group(1)}" is not a section of docs/design.md')
        if re.search(r"\.\./shared|(?<![/\w])(REFERENCE|ARCHITECTURE)\.md", line):
            broken.append(f"{path}:{n}: cites a document outside the repository")

for b in broken:
    print(b)
print(f"citations: {count} checked, {len(broken)} broken")
sys.exit(1 if broken else 0)
EOF
