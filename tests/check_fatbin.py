#!/usr/bin/python3
"""The CUDA backend is in the library for the architectures issue #7 promises: machine code
(ELF) for sm_80 and sm_90, and PTX for later cards. Reads the library's .nv_fatbin section
(objcopy) and walks the fat binary's headers (magic 0xBA55ED50; entries of kind 1 = PTX,
2 = ELF, with their sm version), so no CUDA tool is needed. Usage: check_fatbin.py LIB"""
import os
import struct
import subprocess
import sys
import tempfile

failures = []


def check(cond, msg):
    if not cond:
        failures.append(msg)
        print("FAIL:", msg)


lib = sys.argv[1]
with tempfile.TemporaryDirectory() as d:
    out = os.path.join(d, "fatbin")
    p = subprocess.run(["objcopy", "-O", "binary", "--only-section=.nv_fatbin", lib, out],
                       capture_output=True, text=True)
    check(p.returncode == 0, f"objcopy: {p.stderr}")
    data = open(out, "rb").read() if p.returncode == 0 else b""
found = set()
pos = 0
while pos + 16 <= len(data):
    magic, _, header, size = struct.unpack_from("<IHHQ", data, pos)
    if magic != 0xBA55ED50:
        check(False, f"no fat binary header at byte {pos} (0x{magic:08x})")
        break
    entry, end = pos + header, pos + header + size
    while entry + 32 <= end:
        kind, _, ehead, payload = struct.unpack_from("<HHIQ", data, entry)
        arch = struct.unpack_from("<I", data, entry + 28)[0]
        found.add(({1: "ptx", 2: "elf"}.get(kind, f"kind{kind}"), arch))
        entry += ehead + payload
    pos = end
print("fat binary entries:", sorted(found))
for arch in (80, 90):
    check(("elf", arch) in found, f"no sm_{arch} machine code in {lib}")
check(any(k == "ptx" for k, _ in found), f"no PTX in {lib} (later cards could not run it)")
print("check_fatbin:", f"{len(failures)} failures" if failures else "all checks passed")
sys.exit(1 if failures else 0)
