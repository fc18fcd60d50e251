#!/usr/bin/env bash
# Installs the build to a temporary prefix and uses it as an outside program would: the CMake package
# (examples/cpp built and run on a small synthetic recording), pkg-config, and the Python module.
#   tests/package_consumer_test.sh BUILD_DIR SOURCE_DIR WORK_DIR
set -euo pipefail
build=$1 src=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
prefix=$work/prefix

cmake --install "$build" --prefix "$prefix" > "$work/install.log"
# Only the public headers are installed, and nothing of the build tree's internals.
headers=$(cd "$prefix/include" && find . -type f | sort | tr '\n' ' ')
expected="./esam/device.h ./esam/error.h ./esam/esam_vk.h ./esam/export.h ./esam/recording.h ./esam/session.h ./esam/types.h ./esam/version.h "
if [ "$headers" != "$expected" ]; then
  echo "installed headers: $headers"; echo "expected:          $expected"; exit 1
fi
libdir=$(dirname "$(find "$prefix" -name 'libesam_vk.so' | head -1)")
test -x "$prefix/bin/esam"
test -f "$libdir/cmake/esam_vk/esam_vkConfig.cmake"

# The example consumer, a CMake project of its own, against the installed package.
cmake -S "$src/examples/cpp" -B "$work/example" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release > "$work/example_configure.log"
cmake --build "$work/example" > "$work/example_build.log"
"$prefix/bin/esam" synth --out "$work/scene" --seed 4 --preset small --frames 3 > "$work/synth.log" 2>&1
"$work/example/esam_example" "$work/scene" --masks "$work/scene/masks/sam-like" | tee "$work/example.log"
grep -q "instances over" "$work/example.log"
# A bad input is a clean error and a non-zero exit.
if "$work/example/esam_example" "$work/no_such_recording" 2> "$work/bad.log"; then exit 1; fi
grep -q "no_such_recording: no such folder" "$work/bad.log"

# pkg-config: a one-file program compiled and linked with its flags.
export PKG_CONFIG_PATH=$libdir/pkgconfig
test "$(pkg-config --modversion esam_vk)" = "$(sed -n 's/#define ESAM_VK_VERSION_STRING "\(.*\)"/\1/p' "$prefix/include/esam/version.h")"
printf '#include <esam/esam_vk.h>\n#include <cstdio>\nint main() { std::printf("%%s\\n", esam::library_version()); }\n' > "$work/pc.cpp"
# shellcheck disable=SC2046
g++ "$work/pc.cpp" -o "$work/pc" $(pkg-config --cflags --libs esam_vk) -Wl,-rpath,"$libdir"
"$work/pc"

# The README's C++ program, exactly as written there, against the installed package.
awk '/^## Use it from C\+\+/{s=1} s&&/^```cpp/{c=1;next} c&&/^```/{exit} c' "$src/README.md" > "$work/readme.cpp"
test -s "$work/readme.cpp"
# shellcheck disable=SC2046
g++ "$work/readme.cpp" -o "$work/readme" $(pkg-config --cflags --libs esam_vk) -Wl,-rpath,"$libdir"
"$work/readme" "$work/scene" | tee "$work/readme.log"
grep -q "^instance .*points" "$work/readme.log"

# The installed Python module, when it was built.
pymod=$(find "$prefix" -name 'esam_vk*.so' -path '*-packages*' | head -1)
if [ -n "$pymod" ]; then
  PYTHONPATH=$(dirname "$pymod") /usr/bin/python3 -c "import esam_vk; print('python module', esam_vk.__version__)"
  # The README's Python program as written, on the synthetic recording instead of the shared data.
  awk '/^## Use it from Python/{s=1} s&&/^```python/{c=1;next} c&&/^```/{exit} c' "$src/README.md" |
    sed "s#\"[^\"]*livingroom1-micro\"#\"$work/scene\"#" > "$work/readme.py"
  grep -q "$work/scene" "$work/readme.py"
  (cd "$work" && PYTHONPATH=$(dirname "$pymod") /usr/bin/python3 readme.py) | tee "$work/readme_py.log"
  grep -q "instances; .* map points" "$work/readme_py.log"
  test -f "$work/out/instances.json"
fi
echo "package consumer: OK"
