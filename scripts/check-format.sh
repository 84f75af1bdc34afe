#!/bin/sh
# check-format.sh — the C sources against .clang-format (clang-format 14): src/, cli/, python/src/,
# include/ (.c, .h, .cu) and the tests' C files. Exit 0 when clang-format would change
# nothing; otherwise its warnings (file:line:col) and exit 1. Changes no file.
#   scripts/check-format.sh            check
#   scripts/check-format.sh --count    lines each file would change, and the total
# CLANG_FORMAT names the binary (default: clang-format-14, else clang-format).
cd "$(dirname "$0")/.." || exit 2
CF=${CLANG_FORMAT:-$(command -v clang-format-14 || command -v clang-format)}
[ -n "$CF" ] || { echo "check-format: no clang-format found" >&2; exit 2; }
FILES=$(find src cli include python/src -name '*.c' -o -name '*.h' -o -name '*.cu' | sort;
        ls tests/*.c tests/support/*.c tests/fuzz/*.c 2>/dev/null)
if [ "$1" = "--count" ]; then
    total=0
    for f in $FILES; do
        n=$("$CF" --style=file "$f" | diff "$f" - | grep -c '^<')
        [ "$n" -gt 0 ] && printf '%5d %s\n' "$n" "$f"
        total=$((total + n))
    done
    echo "total: $total lines would change"
    exit 0
fi
# shellcheck disable=SC2086 # (the file list is split on purpose: no names with spaces)
if "$CF" --dry-run -Werror --style=file $FILES; then
    echo "check-format: OK ($(echo "$FILES" | wc -l) files)" >&2
else
    echo "check-format: the files above differ from .clang-format (scripts/check-format.sh --count)" >&2
    exit 1
fi
