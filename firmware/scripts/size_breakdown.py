#!/usr/bin/env python3
"""Where the flash goes: every byte of code attributed to the source file its DWARF line row
names (inlined code counts where it was written, not where it was inlined), summed per crate
or module.

Usage: size_breakdown.py [ELF] [--files] [--top N]
Needs `llvm-dwarfdump` (Debian: apt-get install llvm) and the release ELF with debug info (the
firmware's release profile keeps it; it is not in flash).
"""
import collections
import re
import subprocess
import sys


def comp_dirs(elf):
    """The compilation directory of each line table (DWARF 4: directory 0 of its files)."""
    out = subprocess.run(["llvm-dwarfdump", "--debug-info", elf],
                         capture_output=True, text=True, check=True).stdout
    dirs, stmt = {}, None
    for line in out.splitlines():
        m = re.search(r"DW_AT_stmt_list\s+\(0x([0-9a-f]+)\)", line)
        if m:
            stmt = int(m.group(1), 16)
        m = re.search(r'DW_AT_comp_dir\s+\("(.*)"\)', line)
        if m and stmt is not None:
            dirs[stmt] = m.group(1)
            stmt = None
    return dirs


def rows(elf):
    comp = comp_dirs(elf)
    out = subprocess.run(["llvm-dwarfdump", "--debug-line", elf],
                         capture_output=True, text=True, check=True).stdout
    dirs, files, cur, seq = {}, {}, None, []
    for line in out.splitlines():
        m = re.match(r"debug_line\[0x([0-9a-f]+)\]", line)
        if m:
            dirs, files, cur, seq = {0: comp.get(int(m.group(1), 16), "")}, {}, None, []
            continue
        m = re.match(r'include_directories\[\s*(\d+)\] = "(.*)"', line)
        if m:
            d = m.group(2)
            # Relative include directories are relative to the compilation directory.
            dirs[int(m.group(1))] = d if d.startswith("/") else dirs[0] + "/" + d
            continue
        m = re.match(r"file_names\[\s*(\d+)\]:", line)
        if m:
            cur = int(m.group(1))
            files[cur] = ["?", 0]
            continue
        m = re.match(r'\s+name: "(.*)"', line)
        if m and cur is not None:
            files[cur][0] = m.group(1)
            continue
        m = re.match(r"\s+dir_index: (\d+)", line)
        if m and cur is not None:
            files[cur][1] = int(m.group(1))
            continue
        m = re.match(r"0x([0-9a-f]+)\s+\d+\s+\d+\s+(\d+)\s+\d+\s+\d+\s*(.*)", line)
        if m:
            name, d = files.get(int(m.group(2)), ["?", 0])
            path = name if name.startswith("/") else dirs.get(d, "") + "/" + name
            seq.append((int(m.group(1), 16), path))
            if "end_sequence" in m.group(3):
                # Functions the linker dropped keep address 0 in their sequences: skip them.
                if seq[0][0] != 0:
                    for (a, p), (b, _) in zip(seq, seq[1:]):
                        yield a, b, p
                seq = []


def group(path, by_file):
    m = re.search(r"/library/([\w-]+)/(?:[\w-]+/)*src/(\w+)", path)
    if m and "compiler-builtins" in path:
        sub = re.search(r"compiler-builtins/src/(\w+)", path)
        return "compiler_builtins::" + (sub.group(1) if sub else "?")
    if m:
        return m.group(1) + "::" + m.group(2)
    m = re.search(r"registry/src/[^/]+/([^/]+?)-\d[^/]*/(.*)", path)
    if m:
        return m.group(1) + ("/" + m.group(2) if by_file else "")
    m = re.search(r"/(brain-core|hil-protocol|firmware)/+(.*)", path)
    if m:
        f = m.group(2).replace("src/", "")
        return m.group(1) + ("/" + f if by_file or m.group(1) != "hil-protocol" else "")
    return path


def main():
    args = sys.argv[1:]
    by_file = "--files" in args
    top = 40
    if "--top" in args:
        top = int(args[args.index("--top") + 1])
    elfs = [a for a in args if not a.startswith("--") and not a.isdigit()]
    elf = elfs[0] if elfs else "target/thumbv7m-none-eabi/release/flybrain-firmware"
    owner = {}
    for a, b, p in rows(elf):
        for addr in range(a, b, 2):
            owner[addr] = p
    sums = collections.Counter()
    for p in owner.values():
        sums[group(p, by_file)] += 2
    for k, v in sums.most_common(top):
        print(f"{v:7d}  {k}")
    print(f"{sum(sums.values()):7d}  code bytes with line information")


if __name__ == "__main__":
    main()
