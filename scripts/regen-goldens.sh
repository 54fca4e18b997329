#!/bin/sh
# Regenerates the dem-iso golden PNGs in tests/golden/ from the current plotting code. Review the new images
# (and the git diff) before committing them.
set -e
cd "$(dirname "$0")/.."
cmake --build build -j2 --target calib_tests
DD_REGEN_GOLDENS=1 ./build/tests/calib/calib_tests "[golden]"
git status --short tests/golden
