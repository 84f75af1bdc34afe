#!/bin/sh
# mutate.sh — mutation testing of RSV's core (issue #28). Each mutation of
# scripts/mutations.ini (one expression: file, text before and after, why) is applied in turn
# to a scratch copy of the working tree, rebuilt (release) and run through the release suite;
# a failing suite KILLS it, a passing one lets it SURVIVE. Prints a line a mutation and the
# score. Not in CI (about a minute a mutation on 2 cores).
#
#   scripts/mutate.sh [--check] [--only ID[,ID...]] [--tests REGEX] [--keep]
#     --check   only check that every `before` occurs exactly once (test_mutations_list)
#     --only    these mutations only
#     --tests   ctest -R REGEX instead of the whole suite (a quicker, weaker run)
#     --keep    keep the scratch copy
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
list="$here/scripts/mutations.ini"
check=0 only="" tests="" keep=0
while [ $# -gt 0 ]; do
    case "$1" in
    --check) check=1 ;;
    --only) only="$2"; shift ;;
    --tests) tests="$2"; shift ;;
    --keep) keep=1 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) echo "mutate.sh: unknown option '$1'" >&2; exit 2 ;;
    esac
    shift
done
py=/usr/bin/python3
# tool.py: list | check ROOT | apply ROOT ID | restore ROOT ID (one place for the list's format)
tool=$(mktemp)
trap 'rm -f "$tool"' EXIT
cat > "$tool" <<'PY'
import configparser, os, shutil, sys
cp = configparser.RawConfigParser()
cp.optionxform = str
cp.read(sys.argv[1])
cmd = sys.argv[2]
if cmd == "list":
    print(" ".join(cp.sections()))
    sys.exit(0)
root = sys.argv[3]
def text(m):
    return open(f"{root}/{m['file']}").read()
if cmd == "check":
    bad = 0
    for mid in cp.sections():
        m = cp[mid]
        for key in ("file", "why", "before", "after"):
            if not m.get(key):
                print(f"{mid}: no '{key}'"); bad += 1
        if m.get("file") and not os.path.isfile(f"{root}/{m['file']}"):
            print(f"{mid}: {m['file']}: no such file (has the code moved?)"); bad += 1
        elif m.get("file"):
            n = text(m).count(m["before"])
            if n != 1:
                print(f"{mid}: {m['file']}: the text before occurs {n} times: {m['before']}"); bad += 1
    print(f"{len(cp.sections())} mutations, {bad} problems")
    sys.exit(1 if bad or len(cp.sections()) < 30 else 0)
m = cp[sys.argv[4]]
path = f"{root}/{m['file']}"
if cmd == "apply":
    shutil.copy2(path, path + ".orig")
    s = text(m)
    assert s.count(m["before"]) == 1, f"{sys.argv[4]}: the text before is not there once"
    open(path, "w").write(s.replace(m["before"], m["after"]))
    print(m["why"])
elif cmd == "restore":
    shutil.move(path + ".orig", path)
    os.utime(path)  # newer than the mutant's object file, so that make rebuilds it
PY
if [ "$check" = 1 ]; then
    exec $py "$tool" "$list" check "$here"
fi
$py "$tool" "$list" check "$here" >/dev/null || { $py "$tool" "$list" check "$here"; exit 1; }
scratch=$(mktemp -d /tmp/rsv-mutate.XXXXXX)
[ "$keep" = 1 ] || trap 'rm -f "$tool"; rm -rf "$scratch"' EXIT
echo "scratch copy: $scratch"
(cd "$here" && git ls-files -co --exclude-standard -z | xargs -0 tar cf - ) | (cd "$scratch" && tar xf -)
[ -d "$here/tests/e2e/node_modules" ] && ln -s "$here/tests/e2e/node_modules" "$scratch/tests/e2e/node_modules"
jobs=$(nproc 2>/dev/null || echo 2)
skip='^test_mutations_list$' # (it fails on every mutation by design: the text has changed)
cmake -S "$scratch" -B "$scratch/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
suite() {
    cmake --build "$scratch/build" -j "$jobs" >"$scratch/build.log" 2>&1 || return 2
    if [ -n "$tests" ]; then
        (cd "$scratch/build" && ctest -j "$jobs" --timeout 600 -R "$tests" -E "$skip" >"$scratch/ctest.log" 2>&1) || return 1
    else
        (cd "$scratch/build" && ctest -j "$jobs" --timeout 600 -E "$skip" >"$scratch/ctest.log" 2>&1) || return 1
    fi
    return 0
}
echo "baseline: building and running the suite unmutated"
if ! suite; then
    echo "mutate.sh: the unmutated suite fails (see $scratch/ctest.log); nothing to measure" >&2
    keep=1
    exit 1
fi
ids=$($py "$tool" "$list" list)
[ -n "$only" ] && ids=$(echo "$only" | tr ',' ' ')
killed=0 total=0 survivors=""
for id in $ids; do
    why=$($py "$tool" "$list" apply "$scratch" "$id")
    start=$(date +%s)
    rc=0
    suite || rc=$?
    $py "$tool" "$list" restore "$scratch" "$id"
    total=$((total + 1))
    secs=$(( $(date +%s) - start ))
    case $rc in
    0) verdict=SURVIVED; survivors="$survivors $id" ;;
    1) verdict=KILLED; killed=$((killed + 1))
       failed=$(grep -E '^\s+[0-9]+ - ' "$scratch/ctest.log" | sed 's/^[[:space:]]*[0-9]* - //; s/ (.*//' | tr '\n' ' ') ;;
    *) verdict="KILLED (does not build)"; killed=$((killed + 1)); failed="" ;;
    esac
    printf '%-26s %-8s %4ds  %s\n' "$id" "$verdict" "$secs" "$why"
    [ "$verdict" = KILLED ] && printf '%-26s          by: %s\n' "" "$failed"
done
cmake --build "$scratch/build" -j "$jobs" >/dev/null 2>&1 || true
echo "score: $killed of $total killed$( [ -n "$survivors" ] && echo "; survivors:$survivors" ) ($(date -u +%Y-%m-%d), $(uname -m), $tests)"
[ -z "$survivors" ]
