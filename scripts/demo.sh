#!/usr/bin/env bash
# Installs the dependencies, builds optivol and renders the demo scene (the
# README's first command): a real MRI head (ch2.nii.gz from Debian's
# mricron-data) to out/demo.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/fetch-data.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target optivol
mkdir -p out
build/release/apps/optivol/optivol render scenes/demo.json --stats -o out/demo.png
echo "demo: wrote out/demo.png"
