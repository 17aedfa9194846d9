#!/usr/bin/env bash
# The installed package, used as a user would: installs the build tree into a prefix under the
# build tree, builds tests/consumer (find_package(sphfsi), a copy of demos/embed_bullet.cpp)
# once with plain flags and once with -march=native (the libraries' Eigen layout must not depend
# on the consumer's flags), runs each for a short while with its draft check, and compiles and
# links the same file once through pkg-config.
#   run.sh <build dir> <source dir> <work dir>
set -euo pipefail
rm -rf "$3"
mkdir -p "$3"
build="$(cd "$1" && pwd)" src="$(cd "$2" && pwd)" work="$(cd "$3" && pwd)"
prefix="$work/prefix"
SECONDS=0
cmake --install "$build" --prefix "$prefix" >"$work/install.log" \
  || { cat "$work/install.log"; echo "consumer test: cmake --install failed" >&2; exit 1; }
echo "install: ${SECONDS} s"

# The mesh module (FCL) is installed in the library directory, where a consumer's program finds
# it through the runpath that the package gives it (fsi/src/mesh_bvh.hpp).
module="$(find "$prefix" -name 'libsphfsi_mesh_bvh-*.so' | head -1)"
[ -n "$module" ] || { echo "consumer test: the mesh module was not installed" >&2; exit 1; }
libdir="$(dirname "$module")"

# 0.2 s of simulated time: the crate is then within 20% of its draft (demos/embed_bullet.cpp).
run_args=(--threads 1 --end-time 0.2 --tolerance 0.2)
for flavour in plain native; do
  flags=""
  [ "$flavour" = native ] && flags="-march=native"
  SECONDS=0
  # No build type: the program is a few lines of set-up around the (optimised) libraries.
  cmake -S "$src/tests/consumer" -B "$work/$flavour" -DCMAKE_PREFIX_PATH="$prefix" \
        -DCMAKE_CXX_FLAGS="$flags" -DSPHFSI_EXAMPLE="$src/demos/embed_bullet.cpp" >"$work/$flavour.log" 2>&1 \
    && cmake --build "$work/$flavour" >>"$work/$flavour.log" 2>&1 \
    || { cat "$work/$flavour.log"; echo "consumer test: the $flavour consumer ('$flags') did not configure or build" >&2; exit 1; }
  echo "$flavour consumer ('$flags'): configured and built in ${SECONDS} s"
  readelf -d "$work/$flavour/embed_bullet" | grep -E "R(UN)?PATH" | grep -q "$libdir" \
    || { echo "consumer test: the $flavour consumer has no runpath to $libdir (the mesh module's directory)" >&2; exit 1; }
  SECONDS=0
  "$work/$flavour/embed_bullet" "${run_args[@]}" \
    || { echo "consumer test: the $flavour consumer ('$flags') failed (exit $?)" >&2; exit 1; }
  echo "$flavour consumer: ran in ${SECONDS} s"
done

# pkg-config: compile, link and set the scene up (no step: the runs above have checked those).
SECONDS=0
pcdir="$(dirname "$(find "$prefix" -name sphfsi.pc | head -1)")"
export PKG_CONFIG_PATH="$pcdir${PKG_CONFIG_PATH:+:$PKG_CONFIG_PATH}"
# shellcheck disable=SC2046 # the flags are words
c++ -std=c++20 $(pkg-config --cflags sphfsi) "$src/demos/embed_bullet.cpp" -o "$work/embed_bullet_pc" \
    $(pkg-config --libs sphfsi) -Wl,-rpath,"$(pkg-config --variable=libdir sphfsi)" \
  || { echo "consumer test: the pkg-config build failed (flags: $(pkg-config --cflags --libs sphfsi))" >&2; exit 1; }
"$work/embed_bullet_pc" --threads 1 --end-time 0 --tolerance 1 \
  || { echo "consumer test: the pkg-config build failed to set up its scene (exit $?)" >&2; exit 1; }
echo "pkg-config consumer: built and set up in ${SECONDS} s"
