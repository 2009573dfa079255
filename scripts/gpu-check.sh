#!/bin/bash
# The GPU renderer on a real GPU, from files handed to a machine with an NVIDIA driver
# and no Rust toolchain and no network: `visage bench --gpu` at 1024² and 4096² on the
# default face and on a dense head (the default face Loop-subdivided three times, 540k
# triangles, made there by the binary), every mode the GPU draws, 10 repeats. Writes
# OUT/default.json, OUT/dense.json (the bench's JSON), OUT/table.md (its tables) and
# OUT/adapter.txt, in a few minutes.
#
#   scripts/gpu-check.sh --pack DIR   here (cargo, apt): a stripped release binary, the
#                                     Vulkan loader's Debian package and this script,
#                                     into DIR
#   DIR/gpu-check.sh [OUT]            there: the check (OUT defaults to ./gpu-check-out)
#
# There, the Vulkan loader is the system's where it has one, else the packaged one
# unpacked with `dpkg -x` (or `ar` and `tar` without dpkg); VK_DRIVER_FILES points at
# the NVIDIA ICD when it is not set: the installed ICD file, else one written for the
# driver's libGLX_nvidia.so.0. Environment: SIZES (default 1024,4096), REPEAT (10),
# MODES (every GPU mode), STEPS (3).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
modes=${MODES:-phong,phong-scalar,phong-reflect,gouraud,linear,quadratic,cubic,adaptive,adaptive-auto}

if [ "${1:-}" = "--pack" ]; then
    dir=${2:?usage: scripts/gpu-check.sh --pack DIR}
    mkdir -p "$dir"
    (cd "$here/.." && cargo build --release)
    strip -o "$dir/visage" "$here/../target/release/visage"
    (cd "$dir" && apt-get download libvulkan1)
    cp "$0" "$dir/gpu-check.sh"
    ls -l "$dir"
    exit 0
fi

out=$(mkdir -p "${1:-gpu-check-out}" && cd "${1:-gpu-check-out}" && pwd)
bin=$here/visage
[ -x "$bin" ] || bin=$here/../target/release/visage
[ -x "$bin" ] || { echo "gpu-check: no visage binary beside the script or in target/release" >&2; exit 2; }
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

# The Vulkan loader.
if ! ldconfig -p 2>/dev/null | grep -q 'libvulkan\.so\.1 '; then
    debs=("$here"/libvulkan1_*.deb)
    [ -e "${debs[0]}" ] || { echo "gpu-check: no libvulkan.so.1 and no libvulkan1_*.deb beside the script" >&2; exit 2; }
    for deb in "${debs[@]}"; do
        if command -v dpkg >/dev/null; then
            dpkg -x "$deb" "$scratch/vulkan"
        else
            (cd "$scratch" && ar x "$deb" && mkdir -p vulkan && tar -xf data.tar.* -C vulkan)
        fi
    done
    lib=$(dirname "$(find "$scratch/vulkan" -name 'libvulkan.so.1*' | head -1)")
    export LD_LIBRARY_PATH=$lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
    echo "gpu-check: the Vulkan loader from $(basename "${debs[0]}")"
fi

# The NVIDIA ICD.
if [ -z "${VK_DRIVER_FILES:-}${VK_ICD_FILENAMES:-}" ]; then
    icd=$(find /usr/share/vulkan/icd.d /etc/vulkan/icd.d /usr/local/share/vulkan/icd.d \
        /usr/local/nvidia/share/vulkan/icd.d -name 'nvidia_icd*.json' 2>/dev/null | head -1 || true)
    if [ -z "$icd" ]; then
        glx=$(ldconfig -p 2>/dev/null | awk '/libGLX_nvidia\.so\.0 /{print $NF; exit}')
        [ -n "$glx" ] || glx=$(find / -xdev -name 'libGLX_nvidia.so.0' 2>/dev/null | head -1 || true)
        if [ -n "$glx" ]; then
            icd=$scratch/nvidia_icd.json
            printf '{"file_format_version": "1.0.0", "ICD": {"library_path": "%s", "api_version": "1.3"}}\n' \
                "$glx" > "$icd"
        fi
    fi
    if [ -n "$icd" ]; then
        export VK_DRIVER_FILES=$icd
        echo "gpu-check: VK_DRIVER_FILES=$icd"
    fi
fi

# The adapter: the check is void on a CPU's.
probe=$("$bin" render --gpu --size 64x64 --out "$scratch/probe.png" 2>&1) || true
echo "$probe" | tee "$out/adapter.txt"
if ! grep -q 'on the GPU (' <<<"$probe"; then
    echo "gpu-check: the GPU renderer did not draw (see above)" >&2
    exit 1
fi
if grep -qiE 'llvmpipe|lavapipe|swiftshader|software' <<<"$probe"; then
    echo "gpu-check: warning: the adapter is a CPU's; its times say nothing of a GPU" >&2
fi

"$bin" subdivide --steps "${STEPS:-3}" --out "$scratch/dense.obj" >/dev/null
started=$SECONDS
{
    echo "# visage gpu-check, $(date -u +%Y-%m-%dT%H:%MZ)"
    echo
    grep 'on the GPU (' <<<"$probe" | head -1
    for face in default dense; do
        mesh=()
        [ "$face" = dense ] && mesh=(--mesh "$scratch/dense.obj")
        echo
        echo "## $face face"
        echo
        "$bin" bench --gpu --only "${mesh[@]}" --gpu-sizes "${SIZES:-1024,4096}" \
            --modes "$modes" --repeat "${REPEAT:-10}" --json "$out/$face.json"
    done
} | tee "$out/table.md"
echo "gpu-check: $((SECONDS - started)) s; results in $out"
