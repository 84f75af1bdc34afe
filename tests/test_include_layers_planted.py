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

        # the rank rule (core below render) and the allow-list rule (the server on the public
        # API): each planted include reported once, nothing else changed
        plants = (("src/core/select.c", "core -> render"),
                  ("src/server/routes.c", "server -> render (server may include only"))
        hits = []
        for victim, why in plants:
            path = os.path.join(tmp, victim)
            with open(path) as fh:
                lines = fh.readlines()
            lines.insert(1, '#include "../render/renderer.h"\n')  # as line 2
            with open(path, "w") as fh:
                fh.writelines(lines)
            status, out = run(script, tmp)
            want = '%s:2: #include "../render/renderer.h": %s' % (victim, why)
            mine = [l for l in out if l.startswith(want)]
            if status != 1 or len(mine) != 1:
                sys.exit("planted include not reported (exit %d, want a line starting %r):\n%s"
                         % (status, want, "\n".join(out)))
            hits += mine
            rest = [l for l in out if l not in hits]
            if rest != real[1]:
                sys.exit("planting changed the other lines:\n%s\n---\n%s"
                         % ("\n".join(rest), "\n".join(real[1])))
    print("ok: %d planted includes reported (%s); the copy's result equals the tree's (exit %d, %d lines)"
          % (len(hits), "; ".join(h.split(": ", 2)[-1] for h in hits), real[0], len(real[1])))


if __name__ == "__main__":
    main()
