#!/usr/bin/env python3
"""Doxygen INPUT_FILTER for safelane's headers (docs/Doxyfile.in).

Each public header opens with a plain // comment block after `#pragma once` that states what it
implements, its equations and citations. Doxygen reads only ///, //! and /** */ comments, so
this filter turns that first block into the file's documentation (@file, kept verbatim so the
equations keep their layout). One line is added (Doxygen's source view is one line off below it).
"""
import sys


def main(path):
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    out = list(lines)
    i = 0
    while i < len(lines) and lines[i].strip() in ("", "#pragma once"):
        i += 1
    start = i
    while i < len(lines) and lines[i].startswith("//") and not lines[i].startswith("///"):
        i += 1
    if i > start:
        name = path.replace("\\", "/").split("/include/")[-1]
        out[start] = "/** @file " + name + "\n@verbatim " + lines[start][2:].strip()
        for k in range(start + 1, i):
            out[k] = lines[k][2:]
        out[i - 1] += " @endverbatim */" if i - 1 > start else ""
        if i - 1 == start:
            out[start] += " @endverbatim */"
    sys.stdout.write("\n".join(out))


if __name__ == "__main__":
    main(sys.argv[1])
