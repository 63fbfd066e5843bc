#!/usr/bin/env bash
# Builds deform and runs the GPU benchmark: bench cube big (140,608 particles), the
# 128³ cube (1,061,208 particles) and gripper_pinch_dough with and without series
# output, each on the GPU and on the CPU f32 solver in the same run. Writes
# gpu_bench.md and gpu_bench.json in ${1:-bench-gpu}. Meant to finish in under
# 5 minutes on a machine with an NVIDIA GPU (most of it the CPU reference runs:
# lower --cpu-steps to shorten them).
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-bench-gpu}"
cargo build --release -p deform-cli
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv 2>/dev/null || true
./target/release/deform bench --device gpu --out "$out" --gpu-steps 1000 --cpu-steps "${CPU_STEPS:-50}"
