"""test_include_layers_planted.py — scripts/check-includes.py finds an upward include.

Copies the tree's src/, cli/ and include/ to a temporary directory: the checker's result
there (exit status and lines) must equal the real tree's; then plants an include of the
renderer's internal header into a core/ file and requires exit status 1 and exactly one
new line, naming that file, line, include and the two layers.

    python3 test_include_layers_planted.py SCRIPT ROOT
"""
import os
import shutil
import subprocess
import sys
import tempfile


def run(script, root):
    p = subprocess.run([sys.executable, script, root], capture_output=True, text=True)
    if p.returncode not in (0, 1):
        sys.exit("check-includes.py failed to run (%d): %s" % (p.returncode, p.stderr))
    return p.returncode, p.stdout.splitlines()


def main():
    script, root = sys.argv[1], sys.argv[2]
    real = run(script, root)
    with tempfile.TemporaryDirectory(prefix="rsv-layers-") as tmp:
        for top in ("src", "cli", "include"):
            shutil.copytree(os.path.join(root, top), os.path.join(tmp, top))
        copy = run(script, tmp)
        if copy != real:
            sys.exit("the copy's result differs from the tree's:\n%s\n---\n%s" % (copy, real))

        victim = "src/core/select.c"
        path = os.path.join(tmp, victim)
        with open(path) as fh:
            lines = fh.readlines()
        planted = '#include "../render/renderer.h"\n'
        lines.insert(1, planted)  # as line 2 (the checker reads no comments or #ifs)
        with open(path, "w") as fh:
            fh.writelines(lines)
        status, out = run(script, tmp)
        want = '%s:2: #include "../render/renderer.h": core -> render' % victim
        hits = [l for l in out if l.startswith(want)]
        if status != 1 or len(hits) != 1:
            sys.exit("planted include not reported (exit %d, want a line starting %r):\n%s"
                     % (status, want, "\n".join(out)))
        rest = [l for l in out if l not in hits]
        if rest != real[1]:
            sys.exit("planting changed the other lines:\n%s\n---\n%s"
                     % ("\n".join(rest), "\n".join(real[1])))
    print("ok: planted %s:2 reported (%s); the copy's result equals the tree's (exit %d, %d lines)"
          % (victim, hits[0].split(": ", 2)[-1], real[0], len(real[1])))


if __name__ == "__main__":
    main()
