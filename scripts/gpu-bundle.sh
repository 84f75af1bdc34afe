#!/bin/sh
# scripts/gpu-bundle.sh [BUILD] — packs the CUDA build's rsv, png_compare and GPU-touching
# tests with every shared library they load (except the C library's own and the NVIDIA
# driver) into .gpu-bundle.tar.gz, for a GPU machine that lacks this project's Debian
# packages and cannot fetch them. bench/gpu-check.sh unpacks and uses it when it is there.
# gzip, not xz: the GPU machine may lack xz. The file is git-ignored; the device tool
# carries it (carry: [".gpu-bundle.tar.gz"]).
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
    # the C library's own parts stay the machine's (they must match its libc), and so does
    # the NVIDIA driver
    libc.so.*|libm.so.*|libpthread.so.*|libdl.so.*|librt.so.*|ld-linux*|libresolv.so.*|\
    libnss_*|libutil.so.*|libanl.so.*|libmvec.so.*|libthread_db.so.*|libBrokenLocale.so.*|\
    libcuda.so*|libnvidia*|librsv.so*) ;;
    *) cp -L "$lib" "$stage/lib/" ;;
  esac
done
# what it was built from: bench/gpu-check.sh refuses a bundle of other sources
echo "$(git rev-parse --short HEAD) $(date -u +%FT%TZ)" >"$stage/COMMIT"
"$here/bench/gpu-check.sh" --source-hash >"$stage/SOURCE"
tar -C "$stage" -cf - . | gzip -9 >.gpu-bundle.tar.gz
echo "gpu-bundle: .gpu-bundle.tar.gz, $(du -h .gpu-bundle.tar.gz | cut -f1) ($(ls "$stage/lib" | wc -l) libraries)"
