#!/usr/bin/env bash
# compare.sh — two builds of rsv timed side by side on bench/run's render cases, alternating
# old and new in every round (so drift of the machine falls on both), and the ratio new/old
# of their medians. For changes that must not cost time (issue #23's refactor) or should save
# it. Each measurement is one `rsv render --repeat 5` (the median of 5 renders in one process
# after a warm-up: no load, no PNG).
#
#   bench/compare.sh OLD_RSV NEW_RSV [ROUNDS]      (default 5 rounds)
#
# Data: bench/run's film preset (created in /tmp/rsv-bench if missing) and the real Au(111)
# peak (../shared/data, else the repository's crop).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
old=$(realpath "$1") new=$(realpath "$2") rounds=${3:-5}
work=/tmp/rsv-bench
mkdir -p "$work"
film=$work/film.h5
[ -f "$film" ] || "$old" simulate --preset film -o "$film" >/dev/null 2>&1
au=$here/../shared/data/au111-34idc.h5
[ -f "$au" ] || au=$here/data/au111-crop.h5
tf=$here/docs/examples/film-tf.txt
common=("$film" --threshold 10 --radius 0.0036 --step 0.0018 --tf "$tf" --device cpu --size 1024x1024)
cases=(
  "film 1024² default (lists)|${common[*]}"
  "film 1024² marched|${common[*]} MARCH"
  "film 1024² legacy (octree)|${common[*]} --index octree --skip legacy"
  "film 1024² no skipping|${common[*]} --skip none"
  "film 1024² all samples (march)|$film --threshold 0 --radius 0.0036 --step 0.0018 --tf $tf --device cpu --size 1024x1024"
  "film 128² preview|${common[*]/1024x1024/128x128}"
  "Au(111) 512² default|$au --device cpu --size 512"
  "Au(111) 64² kriging|$au --device cpu --size 64 --interp kriging"
)
declare -A T
one() { # BIN ARGS -> median ms
  local bin=$1 args=$2 env=()
  case $args in *MARCH) env=(RSV_LISTS=0); args=${args% MARCH} ;; esac
  # shellcheck disable=SC2086
  env "${env[@]}" "$bin" render $args -o "$work/c.png" --repeat 5 2>/dev/null |
    sed -n 's/^repeat: .* median \([0-9.]*\) ms.*/\1/p'
}
echo "bench/compare: $(nproc) cores, $(date -u +%F), $rounds rounds alternating old and new"
echo "old: $old"
echo "new: $new"
for ((k = 0; k < rounds; k++)); do
  for c in "${cases[@]}"; do
    name=${c%%|*} args=${c#*|}
    T["$name|old"]+="$(one "$old" "$args") "
    T["$name|new"]+="$(one "$new" "$args") "
  done
done
med() { tr ' ' '\n' | grep . | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
spread() { tr ' ' '\n' | grep . | sort -g | awk 'NR==1{lo=$1} {hi=$1} END {printf "%.1f-%.1f", lo, hi}'; }
printf '%-34s %10s %10s %7s   %s\n' case "old ms" "new ms" new/old "old range | new range"
for c in "${cases[@]}"; do
  name=${c%%|*}
  o=$(echo "${T["$name|old"]}" | med) n=$(echo "${T["$name|new"]}" | med)
  printf '%-34s %10.1f %10.1f %7.3f   %s | %s\n' "$name" "$o" "$n" "$(echo "scale=4; $n / $o" | bc)" \
    "$(echo "${T["$name|old"]}" | spread)" "$(echo "${T["$name|new"]}" | spread)"
done
