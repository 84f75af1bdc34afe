#!/usr/bin/env bash
# bench/gpu-check.sh [OUTDIR] — the GPU backend on a machine with an NVIDIA GPU (issue #7),
# in about 3 minutes on an H100 (every step under a timeout; give the device tool 420 s):
#   1. the tool: the carried .gpu-bundle.tar.gz when there is one (scripts/gpu-bundle.sh:
#      a GPU machine may lack this project's Debian packages and cannot fetch them), else
#      built here with nvcc; nvcc compiles the backend here either way (each kernel's
#      registers and stack printed); a bundle made from other sources is refused;
#   2. the GPU-touching tests (test_gpu_scene, test_render, test_server: with a GPU present
#      the renderer's default device is the GPU);
#   3. the full `film` preset rendered on the CPU and on the GPU, images compared: IDW1 DVR,
#      IDW2 MIP, sum, anisotropy and the legacy octree path within 1 level a channel (fewer
#      than 0.1 % of channels off), kriging at PSNR >= 45 dB;
#   4. timings: 512² and 1024² frames (median of 20 after a warm-up; wall and CUDA events),
#      the upload, the 128² preview, kriging at 1024², the CPU path with 2 threads and with
#      all cores, and the full `sparse` set (121 M samples) at 1024² if time is left.
# Everything goes to OUTDIR/gpu-check.txt (default $OUT or /tmp/gpu-check), with a few
# images. Exit status 1 when a comparison or a test failed.
# `bench/gpu-check.sh --source-hash` prints the hash of the sources a bundle must match.
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
# (the sources of everything the bundle holds: the library, the tool, png_compare, the tests)
source_hash() { (cd "$here" && find src include cli tests/*.c tests/*.h bench/png_compare.c CMakeLists.txt \
  tests/CMakeLists.txt -type f | LC_ALL=C sort | xargs sha1sum | sha1sum | cut -c1-16); }
if [ "${1:-}" = --source-hash ]; then source_hash; exit 0; fi
out=${1:-${OUT:-/tmp/gpu-check}}
work=/tmp/rsv-gpu-check
mkdir -p "$out" "$work"
report=$out/gpu-check.txt
: >"$report"
failed=0
t_start=$(date +%s)
log() { printf '%s\n' "$*" | tee -a "$report"; }
run_log() { "$@" 2>&1 | tee -a "$report"; return "${PIPESTATUS[0]}"; }
bad() { log "FAILED: $*"; failed=1; }

log "== gpu-check $(date -u +%FT%TZ) on $(hostname), $(nproc) cores"
run_log nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.sm --format=csv || bad "nvidia-smi"

# ---- 1. the tool ------------------------------------------------------------------------------
nvcc=$(command -v nvcc || echo /usr/local/cuda/bin/nvcc)
if [ ! -f "$here/.gpu-bundle.tar.gz" ]; then
  log "== building with nvcc here"
  { run_log cmake -S "$here" -B "$work/build" -DCMAKE_BUILD_TYPE=Release -DRSV_CUDA=ON >/dev/null &&
    run_log cmake --build "$work/build" -j "$(nproc)" --target rsv png_compare test_render test_gpu_scene \
      test_server >/dev/null; } || { bad "the build (no bundle, and this machine cannot build RSV)"; exit 1; }
  bin=$work/build
  tests=$work/build/tests
  libs=
else
  rm -rf "$work/bundle" && mkdir -p "$work/bundle" && tar -C "$work/bundle" -xzf "$here/.gpu-bundle.tar.gz" ||
    { bad "unpacking .gpu-bundle.tar.gz"; exit 1; }
  log "== using the carried bundle: built from $(cat "$work/bundle/COMMIT" 2>/dev/null)"
  if [ "$(cat "$work/bundle/SOURCE" 2>/dev/null)" != "$(source_hash)" ]; then
    bad "the bundle was built from other sources than these: run scripts/gpu-bundle.sh again"
    exit 1
  fi
  bin=$work/bundle/bin
  tests=$work/bundle/bin
  libs=$work/bundle/lib # for our programs only: nvcc, tar and the rest keep the machine's
fi
# our programs, with the bundle's libraries when there is one, each under a time limit
with_libs() { local t=$1; shift; LD_LIBRARY_PATH=${libs}${libs:+${LD_LIBRARY_PATH:+:}}${LD_LIBRARY_PATH:-} timeout "$t" "$@"; }
rsv() { with_libs 120 "$bin/rsv" "$@"; }
log "== nvcc $("$nvcc" --version | tail -1): the backend compiles here too (sm_90, per-kernel resources)"
"$nvcc" -c -o "$work/cuda.o" -I"$here/include" -arch=sm_90 -fmad=false -Xptxas -v "$here/src/gpu/cuda.cu" 2>&1 |
  grep -E "Compiling entry|stack frame|registers" | sed 's/ptxas info    : //' | tee -a "$report" ||
  bad "nvcc of src/gpu/cuda.cu"
if ! run_log rsv --version; then # e.g. a C library older than the bundle's (built on Debian 12: glibc 2.36)
  log "$(ldd --version 2>&1 | head -1)"
  with_libs 10 ldd "$bin/rsv" 2>&1 | grep -Ei "not found|version" | tee -a "$report"
  bad "rsv does not start"; exit 1
fi
rsv --version | grep -q "^GPU: none" && bad "rsv finds no GPU"

# ---- 2. tests that touch the GPU --------------------------------------------------------------
log "== tests (the renderer's default device is the GPU here)"
with_libs 120 "$tests/test_gpu_scene" >"$work/t1.txt" 2>&1 || bad "test_gpu_scene"
grep -E "GPU:|CHECK|checks" "$work/t1.txt" | tee -a "$report"
mkdir -p "$work/t"
with_libs 120 "$tests/test_render" "$work/t" >"$work/t2.txt" 2>&1 || bad "test_render"
tail -3 "$work/t2.txt" | tee -a "$report"
with_libs 150 "$tests/test_server" >"$work/t3.txt" 2>&1 || bad "test_server"
tail -3 "$work/t3.txt" | tee -a "$report"

# ---- 3. CPU and GPU images of the film preset ---------------------------------------------------
film=$work/film.h5
[ -f "$film" ] || run_log rsv simulate --preset film -o "$film" || bad "simulate film"
F=("$film" --threshold 10 --radius 0.0036 --step 0.0018 --tf "$here/docs/examples/film-tf.txt")
compare() { # NAME exact|psnr ARGS...: 512² on the CPU (all cores) and on the GPU
  local name=$1 want=$2; shift 2
  rsv render "${F[@]}" --quiet --size 512x512 "$@" --device cpu -o "$work/cpu-$name.png" >/dev/null ||
    { bad "$name: CPU render"; return; }
  rsv render "${F[@]}" --quiet --size 512x512 "$@" --device cuda -o "$work/gpu-$name.png" >/dev/null ||
    { bad "$name: GPU render"; return; }
  local res worst share
  res=$(with_libs 30 "$bin/png_compare" "$work/cpu-$name.png" "$work/gpu-$name.png" 45) || bad "$name: PSNR below 45 dB"
  log "$(printf '%-10s %s' "$name" "$res")"
  worst=$(echo "$res" | sed -n 's/.*max difference \([0-9]*\).*/\1/p')
  share=$(echo "$res" | sed -n 's/.*, \([0-9.]*\)% of channels differ.*/\1/p')
  if [ "$want" = exact ] && { [ "${worst:-999}" -gt 1 ] || awk "BEGIN { exit !(${share:-100} > 0.1) }"; }; then
    bad "$name: the GPU's image is off by up to ${worst:-?} levels in ${share:-?} % of channels"
  fi
}
log "== CPU vs GPU, film 512² (5,697,900 samples, threshold 10, r 0.0036)"
compare idw1 exact
compare idw2-mip exact --interp idw2 --mode mip
compare sum exact --mode sum
compare kriging psnr --interp kriging --kriging-max 16
compare aniso exact --aniso 1,0.3,0,0.3,0.5,0,0,0,2
compare legacy exact --index octree --skip legacy
cp "$work/cpu-idw1.png" "$work/gpu-idw1.png" "$work/gpu-kriging.png" "$out/" 2>/dev/null

# ---- 4. timings ---------------------------------------------------------------------------------
log "== timings (median of 20 after a warm-up unless said)"
timing() { # LABEL ARGS...
  local label=$1; shift
  local o
  o=$(rsv render "$@" 2>&1) || { bad "$label: $(echo "$o" | tail -1)"; return; }
  log "$label"
  echo "$o" | grep -E "^(repeat|device|search|gpu):" | sed 's/^/    /' | tee -a "$report"
}
timing "film 1024² GPU" "${F[@]}" --size 1024x1024 --device cuda --repeat 20 -o "$work/g.png"
timing "film 512² GPU" "${F[@]}" --size 512x512 --device cuda --repeat 20 -o "$work/g.png"
timing "film 128² GPU (preview)" "${F[@]}" --size 128x128 --device cuda --repeat 20 -o "$work/g.png"
timing "film 1024² GPU, kriging K=16 (median of 5)" "${F[@]}" --size 1024x1024 --interp kriging \
  --kriging-max 16 --device cuda --repeat 5 -o "$work/g.png"
timing "film 1024² CPU, 2 threads (median of 3)" "${F[@]}" --size 1024x1024 --device cpu --threads 2 \
  --repeat 3 -o "$work/c.png"
timing "film 1024² CPU, $(nproc) threads (median of 5)" "${F[@]}" --size 1024x1024 --device cpu \
  --repeat 5 -o "$work/c.png"
sparse=$work/sparse.h5
if [ $(( $(date +%s) - t_start )) -lt 200 ]; then
  [ -f "$sparse" ] || rsv simulate --preset sparse -o "$sparse" >/dev/null 2>&1 || bad "simulate sparse"
  timing "sparse 1024² GPU (120,795,480 raw samples, threshold 10; median of 10)" "$sparse" --threshold 10 \
    --size 1024x1024 --device cuda --repeat 10 -o "$work/s.png"
  cp "$work/s.png" "$out/gpu-sparse.png" 2>/dev/null
else
  log "sparse: skipped (over 200 s used)"
fi
log "== done in $(( $(date +%s) - t_start )) s; $([ $failed = 0 ] && echo 'all checks passed' || echo 'SOME CHECKS FAILED')"
exit $failed
