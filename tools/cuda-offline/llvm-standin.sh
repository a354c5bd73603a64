#!/usr/bin/env bash
# Lets a machine that cannot reach GitHub build `--features cuda`, by standing Debian's LLVM 19 in
# for the tracel-llvm 23 bundle that cubecl-cuda 0.11's build downloads (docs/burn.md §10).
#
# cubecl-cuda always depends on cubecl-llvm, whose build asks `llvm-config` inside the bundle's
# directory for the LLVM archives to link. This script fills that directory, once per machine:
#   bin/llvm-config  LLVM 19's, with its system libraries as -l names and with lib/ as libdir;
#   lib/             LLVM 19's static archives (links) and libhra_llvm20_compat.a: the eight C API
#                    functions llvm-sys 231 binds that LLVM 19 lacks (llvm20_c_api.cpp);
#   .tracel-llvm-installed, the bundle's "already installed" sentinel.
# Then `cargo build --features cuda` builds and links offline. The kernels hra runs on CUDA go
# through LLVM's NVPTX backend (or NVRTC with cubecl-cuda's `cpp` feature); with the stand-in it
# is LLVM 19's.
#
# Needs (apt): llvm-19-dev libpolly-19-dev libz3-dev libzstd-dev libxml2-dev zlib1g-dev g++.
# Usage: tools/cuda-offline/llvm-standin.sh        (exit 2 with one line if something is missing)
set -euo pipefail

llvm=/usr/lib/llvm-19
here=$(cd "$(dirname "$0")" && pwd)
bundle="${XDG_DATA_HOME:-$HOME/.local/share}/tracel/tracel-llvm-23.1.0-4"
marker="$bundle/.hra-llvm19-standin"

fail() { echo "llvm-standin: $*" >&2; exit 2; }
[ -x "$llvm/bin/llvm-config" ] || fail "$llvm/bin/llvm-config not found; apt-get install llvm-19-dev libpolly-19-dev libz3-dev libzstd-dev libxml2-dev zlib1g-dev"
[ -e "$llvm/lib/libPolly.a" ] || fail "$llvm/lib/libPolly.a not found; apt-get install libpolly-19-dev"
for lib in z3 zstd xml2 z; do
  [ -e "/usr/lib/x86_64-linux-gnu/lib$lib.so" ] || fail "lib$lib.so not found; apt-get install libz3-dev libzstd-dev libxml2-dev zlib1g-dev"
done
command -v g++ > /dev/null || fail "g++ not found; apt-get install g++"
if [ -e "$bundle" ] && [ ! -e "$marker" ]; then
  fail "$bundle holds a real tracel-llvm bundle; nothing to do (remove it to use the stand-in)"
fi

rm -rf "$bundle"
mkdir -p "$bundle/bin" "$bundle/lib"
ln -s "$llvm"/lib/*.a "$bundle/lib/"
g++ -c -O2 -fPIC $("$llvm/bin/llvm-config" --cxxflags) "$here/llvm20_c_api.cpp" -o "$bundle/lib/llvm20_c_api.o"
ar rcs "$bundle/lib/libhra_llvm20_compat.a" "$bundle/lib/llvm20_c_api.o"
cat > "$bundle/bin/llvm-config" <<WRAPPER
#!/bin/sh
# LLVM 19's llvm-config standing in for the tracel-llvm bundle (tools/cuda-offline/llvm-standin.sh).
case " \$* " in
  *" --libdir "*) echo "$bundle/lib" ;;
  *" --libs "*) echo "-lhra_llvm20_compat \$("$llvm/bin/llvm-config" "\$@")" ;;
  *) "$llvm/bin/llvm-config" "\$@" | sed -e 's#/usr/lib/x86_64-linux-gnu/lib\([A-Za-z0-9_+]*\)\.so#-l\1#g' ;;
esac
WRAPPER
chmod +x "$bundle/bin/llvm-config"
touch "$marker" "$bundle/.tracel-llvm-installed"
echo "llvm-standin: LLVM $("$llvm/bin/llvm-config" --version) stands in at $bundle; cargo build --features cuda links offline"
