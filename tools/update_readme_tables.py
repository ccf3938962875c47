#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Pastes generated tables into README.md (standard library only).

Each block of the README between
    <!-- begin FILE -->
    <!-- end FILE -->
is replaced by the contents of FILE (relative to the repository root), e.g.
docs/tradeoff_table.md, which `xmpvo bench configs/tradeoff.json --out docs` writes. So the
README's tables are the bench's, never typed by hand:

    ./build/xmpvo bench configs/tradeoff.json --out docs && tools/update_readme_tables.py
"""
import os
import re
import sys

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
readme_path = os.path.join(root, "README.md")
with open(readme_path) as f:
    readme = f.read()


def paste(m):
    name = m.group(1)
    with open(os.path.join(root, name)) as f:
        body = f.read().rstrip("\n")
    return "<!-- begin %s -->\n%s\n<!-- end %s -->" % (name, body, name)


updated, n = re.subn(r"<!-- begin (\S+) -->\n.*?<!-- end \1 -->", paste, readme, flags=re.S)
if n == 0:
    sys.exit("update_readme_tables: no <!-- begin FILE --> ... <!-- end FILE --> block in README.md")
tmp = readme_path + ".tmp"
with open(tmp, "w") as f:
    f.write(updated)
os.replace(tmp, readme_path)
print("update_readme_tables: %d block(s) pasted" % n)
