#!/bin/sh
# scripts/gpu-bundle.sh [BUILD] — packs the CUDA build's rsv, png_compare and GPU-touching
# tests with every shared library they load (except the C library's own and the NVIDIA
# driver) into .gpu-bundle.tar.xz, for a GPU machine that lacks this project's Debian
# packages and cannot fetch them. bench/gpu-check.sh unpacks and uses it when it is there.
# The file is git-ignored; the device tool carries it (carry: [".gpu-bundle.tar.xz"]).
set -eu
build=${1:-build}
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
cmake --build "$build" --target rsv png_compare test_render test_gpu_scene test_server >/dev/null
nm -C "$build/librsv.so" | grep -q level_kernel ||
  { echo "gpu-bundle: $build has no CUDA backend (configure with -DRSV_CUDA=ON)" >&2; exit 1; }
stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
mkdir -p "$stage/bin" "$stage/lib"
bins="$build/rsv $build/png_compare $build/tests/test_render $build/tests/test_gpu_scene $build/tests/test_server"
cp $bins "$stage/bin/"
cp -L "$build/librsv.so.0" "$stage/lib/"
for lib in $(ldd $bins | awk '/=>/ && $3 ~ /^\// {print $3}' | sort -u); do
  case $(basename "$lib") in
    libc.so.*|libm.so.*|libpthread.so.*|libdl.so.*|librt.so.*|ld-linux*|libcuda.so*|librsv.so*) ;;
    *) cp -L "$lib" "$stage/lib/" ;;
  esac
done
echo "$(git rev-parse --short HEAD)$(git diff --quiet HEAD -- src include cli || echo +changes) $(date -u +%FT%TZ)" >"$stage/COMMIT"
tar -C "$stage" -cJf .gpu-bundle.tar.xz .
echo "gpu-bundle: .gpu-bundle.tar.xz, $(du -h .gpu-bundle.tar.xz | cut -f1) ($(ls "$stage/lib" | wc -l) libraries)"
