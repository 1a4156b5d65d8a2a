#!/usr/bin/env python3
"""Lists product source files over a line limit and functions whose body is over a line limit.

Usage: scripts/check_sizes.py [--file-limit 1000] [--function-limit 150] [FOLDER ...]
(default folders: noise io volumes gpu tools python/src).  Exit status 1 when anything is over.

A function is a brace block opened after a closing parenthesis (and optional qualifiers such
as const, noexcept, override, an attribute or a trailing return type) at namespace or class
scope; its length is counted from the line of its name to the line of its closing brace.
Comments, strings and preprocessor lines are blanked first, so braces in them do not count.
Lambdas and blocks inside a function count towards that function.
"""
import argparse
import os
import re
import sys

EXTS = (".h", ".hpp", ".cpp", ".cc", ".inc", ".glsl")
KEYWORD_BLOCKS = re.compile(r"\b(namespace|struct|class|union|enum|extern)\b")


def strip(text):
    """Blank comments, string and character literals and preprocessor lines (keeping newlines)."""
    out, i, n = [], 0, len(text)
    at_line_start = True
    while i < n:
        c = text[i]
        if at_line_start and c == "#":
            # a preprocessor line, with its continuations
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    out.append("\n")
                    i += 2
                    continue
                i += 1
            continue
        if c == "/" and text.startswith("//", i):
            while i < n and text[i] != "\n":
                i += 1
            continue
        if c == "/" and text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("".join("\n" if ch == "\n" else " " for ch in text[i:j]))
            i = j
            continue
        if c == "R" and text.startswith('R"', i) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            k = text.find("(", i + 2)
            delim = text[i + 2:k]
            j = text.find(")" + delim + '"', k)
            j = n if j < 0 else j + len(delim) + 2
            out.append('""' + "".join("\n" if ch == "\n" else " " for ch in text[i + 2:j]))
            i = j
            continue
        if c in "\"'":
            # a quote after a digit is a digit separator (1'000), not a literal
            if c == "'" and i > 0 and text[i - 1].isalnum():
                out.append(" ")
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            out.append(c + " " * (min(j, n) - i - 1) + c)
            i = j + 1
            continue
        out.append(c)
        at_line_start = c == "\n" or (at_line_start and c in " \t")
        i += 1
    return "".join(out)


def functions(text):
    """(name, first line, last line) of each function body at namespace or class scope."""
    s = strip(text)
    line_of = [0] * (len(s) + 1)
    ln = 1
    for i, ch in enumerate(s):
        line_of[i] = ln
        if ch == "\n":
            ln += 1
    line_of[len(s)] = ln
    found = []
    # stack of scopes: 'ns' (namespace, class: functions may open here) or 'body'
    stack = []
    stmt_start = 0
    i, n = 0, len(s)
    while i < n:
        c = s[i]
        if c in ";":
            stmt_start = i + 1
        elif c == "{":
            head = s[stmt_start:i]
            in_body = any(t[0] == "body" for t in stack)
            if in_body:
                stack.append(("block", i))
            elif KEYWORD_BLOCKS.search(head) and not re.search(r"\)[\s\w]*$", head):
                stack.append(("ns", i))
            elif re.search(r"\)[\s\w:<>,&*\[\]()\->]*$", head) and "=" not in head.split("(")[0].replace("operator", ""):
                m = re.search(r"([~\w:]+(?:<[^(){};]*>)?)\s*\(", head)
                name = m.group(1) if m else "?"
                first = line_of[stmt_start + len(head) - len(head.lstrip())]
                stack.append(("body", i, name, first))
            else:
                stack.append(("block", i))
            stmt_start = i + 1
        elif c == "}":
            if stack:
                top = stack.pop()
                if top[0] == "body":
                    found.append((top[2], top[3], line_of[i]))
            stmt_start = i + 1
        elif c == ":" and (not stack or stack[-1][0] == "ns"):
            # access specifiers (public:) end a class member's head; '::' does not
            if not (i + 1 < n and s[i + 1] == ":") and not (i > 0 and s[i - 1] == ":"):
                head = s[stmt_start:i].strip()
                if head in ("public", "private", "protected"):
                    stmt_start = i + 1
        i += 1
    return found


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--file-limit", type=int, default=1000)
    ap.add_argument("--function-limit", type=int, default=150)
    ap.add_argument("folders", nargs="*", default=["noise", "io", "volumes", "gpu", "tools", "python/src"])
    a = ap.parse_args()
    over = 0
    paths = []
    for folder in a.folders:
        if os.path.isfile(folder):
            paths.append(folder)
            continue
        for root, _, files in os.walk(folder):
            paths += [os.path.join(root, f) for f in files if f.endswith(EXTS)]
    for path in sorted(paths):
        with open(path, encoding="utf-8", errors="replace") as f:
            text = f.read()
        lines = text.count("\n")
        if lines > a.file_limit:
            print(f"{path}: {lines} lines (limit {a.file_limit})")
            over += 1
        for name, first, last in functions(text):
            length = last - first + 1
            if length > a.function_limit:
                print(f"{path}:{first}: {name} is {length} lines (limit {a.function_limit})")
                over += 1
    print(f"{len(paths)} files checked, {over} over the limits")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
