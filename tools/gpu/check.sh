#!/usr/bin/env bash
# The one-command GPU check (issue 26, item 5; docs/gpu.md): on a GPU machine with no network and
# no Rust toolchain, runs the hra binary that `just gpu-bundle` built elsewhere and measures, for
# each GPU backend the binary has and the machine can use (cuda, wgpu):
#   1. equality with flex: a tiny config's run (tiny Procgen maze, IMPALA, 2 updates) on the GPU
#      and on flex give the same metrics.csv within tests/train_cli.rs' tolerances;
#   2. the IMPALA 64×64 training step (`hra bench train-step`) at batch 256 and 2048, and the
#      PyTorch peer (tools/peers/torch_impala_step.py --device cuda) at the same batches;
#   3. `hra bench rollout configs/procgen-coinrun.json --set env.art=hra --updates 3` (hra's art:
#      procgen's pictures are not imported offline);
#   4. that config's first update against flex's, as in 1, while the time budget lasts.
# It writes one JSON report (--out, default gpu-check.json) with every figure, the device, the
# binary's commit and features, and each step's status: what was skipped and why, what failed.
# Every step's stderr goes to the log beside it (gpu-check.log). A failing step is recorded and
# the check goes on. The steps run in that order until --budget seconds (default 280, so the
# whole check stays under 5 minutes) are spent; later steps are recorded as skipped.
#
# Exit status: 0 when every step that ran succeeded and every equality check passed (skips, such
# as a backend not compiled in or no PyTorch, do not fail it); 1 when an equality check failed, a
# step failed or timed out, or no GPU step could run at all; 2 for bad usage (one line on stderr).
#
# --quick: the same steps at toy sizes (the tiny MiniGrid config, 1 update; the MiniGrid CNN's
# 7×7 training step at batch 64) so that the script itself is tested on a CPU machine, against
# wgpu on lavapipe (tests/gpu_check.rs). --hra PATH runs that binary instead of a bundle's;
# --backends picks the GPU backends (default cuda,wgpu: each that the binary has and can use).
#
# Needs bash, coreutils and python3 (the standard library; tools/gpu/check_results.py does the
# JSON and CSV work); PyTorch only for the peer.
set -euo pipefail
export LC_ALL=C # `.` as the decimal point of $EPOCHREALTIME and awk, whatever the machine's locale

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
usage="usage: tools/gpu/check.sh [--bundle DIR | --hra PATH] [--out FILE] [--backends cuda,wgpu] [--python PY] [--budget SECONDS] [--quick]"
bad_usage() { # one line naming the problem and the fix, exit 2
    echo "check.sh: $1" >&2
    exit 2
}

bundle="$repo/target/gpu-bundle"
bundle_given=0
hra=""
out="gpu-check.json"
python="python3"
backends="cuda,wgpu"
budget=280
quick=0
while (($#)); do
    case $1 in
    --bundle | --hra | --out | --backends | --python | --budget)
        (($# >= 2)) && [[ -n $2 ]] || bad_usage "$1 needs a value; $usage"
        case $1 in
        --bundle) bundle=$2 bundle_given=1 ;;
        --hra) hra=$2 ;;
        --out) out=$2 ;;
        --backends) backends=$2 ;;
        --python) python=$2 ;;
        --budget) budget=$2 ;;
        esac
        shift 2
        ;;
    --quick) quick=1 && shift ;;
    -h | --help) echo "$usage" && exit 0 ;;
    *) bad_usage "unknown argument $1; $usage" ;;
    esac
done
[[ $budget =~ ^[0-9]+$ ]] && ((budget > 0)) || bad_usage "--budget $budget: a whole number of seconds, e.g. --budget 280"
[[ ,$backends, =~ ^(,(cuda|wgpu))+,$ ]] || bad_usage "--backends $backends: a comma-separated list of cuda and wgpu, e.g. --backends cuda"
command -v python3 >/dev/null || bad_usage "python3 not found: the check's bookkeeping (tools/gpu/check_results.py) needs it"
if [[ -n $hra ]]; then
    [[ -f $hra && -x $hra ]] || bad_usage "--hra $hra: not an executable file; pass the hra binary, or --bundle DIR"
    ((bundle_given == 0)) || bad_usage "--hra and --bundle: pass one of them"
elif [[ ! -d $bundle ]]; then
    bad_usage "--bundle $bundle: no such directory; build it with \`just gpu-bundle\` where Rust is installed and bring target/gpu-bundle along, or pass --hra PATH"
elif [[ ! -f $bundle/hra.xz && ! -f $bundle/hra ]]; then
    bad_usage "--bundle $bundle: neither hra.xz nor hra is in it; rebuild it with \`just gpu-bundle\`"
fi
out_dir=$(dirname "$out")
[[ -d $out_dir ]] || bad_usage "--out $out: the directory $out_dir does not exist"
# Absolute, since the steps run from the repository root.
out=$(realpath -m -- "$out")
bundle=$(realpath -m -- "$bundle")
[[ -z $hra ]] || hra=$(realpath -- "$hra")
log="${out%.json}.log"
: >"$log"

deadline=$((SECONDS + budget))
min_step=15 # a step with less time left than this is skipped rather than started
work=$(mktemp -d "${TMPDIR:-/tmp}/hra-gpu-check.XXXXXX")
trap 'rm -rf "$work"' EXIT
records="$work/records.jsonl"
results() { python3 "$here/check_results.py" "$@"; }
record() { results record "$records" "$@"; }
meta() { results meta "$records" "$@"; }
cd "$repo" # the configs are named relative to the repository root

# The binary: the bundle's (xz-compressed there, unpacked here) or --hra's.
if [[ -n $hra ]]; then
    binary=$hra
    meta binary "$hra"
    meta commit "$(git -C "$repo" rev-parse HEAD 2>/dev/null || echo unknown)"
else
    binary="$work/hra"
    if [[ -f $bundle/hra.xz ]]; then
        if command -v xz >/dev/null; then
            xz -dc "$bundle/hra.xz" >"$binary"
        else
            python3 -c 'import lzma, shutil, sys; shutil.copyfileobj(lzma.open(sys.argv[1]), open(sys.argv[2], "wb"))' "$bundle/hra.xz" "$binary"
        fi
        chmod +x "$binary"
    else
        cp "$bundle/hra" "$binary"
    fi
    meta binary "$bundle"
    if [[ -f $bundle/manifest.json ]]; then
        meta bundle "$(cat "$bundle/manifest.json")" --json
        meta commit "$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1])).get("commit", "unknown"))' "$bundle/manifest.json")"
    fi
fi
meta mode "$( ((quick)) && echo quick || echo full)"
meta budget_s "$budget" --json
meta cpus "$(nproc)" --json
meta started "$(date -u +%Y-%m-%dT%H:%M:%SZ)"

# Vulkan (wgpu): the system's loader when it has one, else the bundle's (Debian's libvulkan1).
if python3 -c 'import ctypes; ctypes.CDLL("libvulkan.so.1")' 2>/dev/null; then
    meta vulkan_loader system
elif [[ -n $bundle && -f $bundle/libvulkan.so.1 ]]; then
    mkdir -p "$work/lib"
    cp "$bundle/libvulkan.so.1" "$work/lib/"
    export LD_LIBRARY_PATH="$work/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
    meta vulkan_loader "bundled (the system has no libvulkan.so.1)"
else
    meta vulkan_loader "none: no libvulkan.so.1 here or in the bundle"
fi
# The other libraries the binary links beyond glibc and libstdc++ (a cuda build's LLVM needs
# libz and libzstd): the system's where it has them, else the bundle's copies in libs/.
if [[ -n $bundle && -d $bundle/libs ]]; then
    for lib in "$bundle"/libs/*; do
        name=$(basename "$lib")
        if ! python3 -c 'import ctypes, sys; ctypes.CDLL(sys.argv[1])' "$name" 2>/dev/null; then
            mkdir -p "$work/lib"
            cp "$lib" "$work/lib/"
            export LD_LIBRARY_PATH="$work/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
            meta "library_$name" "bundled (the system has none)"
        fi
    done
fi
# Mesa and the NVIDIA Vulkan driver complain on stderr without a runtime directory (burn.md §7).
if [[ ! -d ${XDG_RUNTIME_DIR:-} ]]; then
    export XDG_RUNTIME_DIR="$work/xdg"
    mkdir -m 700 "$XDG_RUNTIME_DIR"
fi

# run_step NAME LIMIT [record flags…] [--figures] -- CMD…: runs CMD for at most LIMIT seconds (or
# what is left of the budget) with its stdout in $work/NAME.out and its stderr appended to the log,
# and records it (--figures: its stdout is the step's JSON figures). Returns CMD's exit status, or
# 1 when the budget was spent and the step skipped.
run_step() {
    local name=$1 limit=$2
    shift 2
    local flags=() figures=0
    while [[ $1 != -- ]]; do
        if [[ $1 == --figures ]]; then figures=1; else flags+=("$1"); fi
        shift
    done
    shift
    local left=$((deadline - SECONDS))
    if ((left < min_step)); then
        record --step "$name" --status skipped --reason "the time budget (--budget $budget s) was spent" "${flags[@]}"
        return 1
    fi
    ((limit <= left)) || limit=$left
    printf '\n== %s (at most %d s): %s\n' "$name" "$limit" "$*" >>"$log"
    local start=$EPOCHREALTIME rc=0
    timeout -k 10 "$limit" "$@" >"$work/$name.out" 2>"$work/$name.err" || rc=$?
    local seconds
    seconds=$(awk -v a="$start" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.2f", b - a }')
    cat "$work/$name.err" >>"$log"
    case $rc in
    0)
        ((figures)) && flags+=(--result "$work/$name.out")
        record --step "$name" --status ok --seconds "$seconds" "${flags[@]}"
        ;;
    124 | 137)
        record --step "$name" --status timed_out --seconds "$seconds" --reason "stopped after $limit s" "${flags[@]}"
        ;;
    *)
        local why
        why=$(grep -v '^[[:space:]]*$' "$work/$name.err" | tail -n 1 | cut -c1-300 || true)
        record --step "$name" --status failed --seconds "$seconds" --reason "exit $rc: ${why:-no message}" "${flags[@]}"
        ;;
    esac
    return $rc
}

# The sizes: the issue's (full), or toy ones that lavapipe runs in seconds (--quick).
if ((quick)); then
    tiny_config=configs/tiny/multiroom-ppo.json tiny_updates=1 tiny_sets=()
    rollout_config=configs/tiny/multiroom-ppo.json rollout_updates=1 rollout_sets=()
    step_workload=(--net minigrid-cnn --size 7 --actions 7 --heads 5 --blocks 1 --block-secs 0.5)
    batches=(64)
    peer_workload=(--size 64 --heads 5 --repeat 1 --steps 2)
else
    tiny_config=configs/tiny/procgen-maze.json tiny_updates=2 tiny_sets=(--set env.art=hra)
    rollout_config=configs/procgen-coinrun.json rollout_updates=3 rollout_sets=(--set env.art=hra)
    step_workload=(--net impala --size 64 --actions 15 --heads 5 --blocks 3 --block-secs 2)
    batches=(256 2048)
    peer_workload=(--size 64 --heads 5 --repeat 3)
fi

# The device: the driver's view (when nvidia-smi is here) and each compiled backend's.
if command -v nvidia-smi >/dev/null; then
    if run_step nvidia-smi 30 -- nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader; then
        meta gpus "$(python3 -c '
import csv, json, sys
rows = [r for r in csv.reader(open(sys.argv[1]), skipinitialspace=True) if r]
print(json.dumps([dict(zip(("name", "driver_version", "memory_total"), r)) for r in rows]))' "$work/nvidia-smi.out")" --json ||
            true
    fi
else
    record --step nvidia-smi --status skipped --reason "nvidia-smi not found"
fi
if ! run_step devices 60 -- "$binary" bench devices --json ||
    ! meta devices "$(cat "$work/devices.out")" --json; then
    # Nothing else can run: the binary does not start here (or cannot list its backends).
    results report "$records" "$out" || true
    exit 1
fi
gpu_backends=()
for b in cuda wgpu; do
    state="" what=""
    IFS=$'\t' read -r state what < <(results backend "$work/devices.out" "$b") || true
    if [[ ,$backends, != *,$b,* ]]; then
        record --step "backend-$b" --status skipped --reason "not asked for (--backends $backends)"
    elif [[ $state == usable ]]; then
        gpu_backends+=("$b")
    else
        record --step "backend-$b" --status skipped --reason "$what"
    fi
done

# equality NAME CONFIG UPDATES LIMIT SETS…: CONFIG's first UPDATES updates on flex and on each GPU
# backend, and check_results.py's comparison of their metrics.csv.
equality() {
    local name=$1 config=$2 updates=$3 limit=$4
    shift 4
    ((${#gpu_backends[@]})) || return 0
    local per_update
    per_update=$(results per-update "$config")
    local train=(train "$config" --set eval.interval=0 --set "total_steps=$((updates * per_update))" "$@")
    local flex_ok=1
    run_step "train-flex-$name" "$limit" --backend flex -- \
        "$binary" "${train[@]}" --set backend=flex --out "$work/run-flex-$name" || flex_ok=0
    local b
    for b in "${gpu_backends[@]}"; do
        local at=(--section equality --backend "$b" --key "$name")
        if ! run_step "train-$b-$name" "$limit" --backend "$b" -- \
            "$binary" "${train[@]}" --set "backend=$b" --out "$work/run-$b-$name"; then
            record --step "equality-$b-$name" --status skipped --reason "the $b run did not complete (train-$b-$name)"
        elif ((flex_ok == 0)); then
            record --step "equality-$b-$name" --status skipped --reason "the flex run did not complete (train-flex-$name)"
        elif results equal "$work/run-flex-$name" "$work/run-$b-$name" "$updates" >"$work/equality-$b-$name.json"; then
            record --step "equality-$b-$name" --status ok "${at[@]}" --result "$work/equality-$b-$name.json"
        else
            record --step "equality-$b-$name" --status failed --reason "metrics differ from flex's" "${at[@]}" \
                --result "$work/equality-$b-$name.json"
        fi
    done
}

# 1. Equality on the tiny config.
equality tiny "$tiny_config" "$tiny_updates" 150 "${tiny_sets[@]}"

# 2. The training step, ours and PyTorch's, largest batch first (the issue's target is at 2048).
for ((i = ${#batches[@]} - 1; i >= 0; i--)); do
    batch=${batches[i]}
    for b in "${gpu_backends[@]}"; do
        run_step "train-step-$b-$batch" 150 --section train_step --backend "$b" --key "$batch" --figures -- \
            "$binary" bench train-step "${step_workload[@]}" --batch "$batch" --backend "$b" --json || true
    done
done
printf '\n== torch probe: %s\n' "$python" >>"$log"
if ! torch_state=$(timeout 60 "$python" -c 'import torch; print(torch.__version__, torch.cuda.is_available())' 2>>"$log"); then
    record --step torch-cuda --status skipped --reason "torch is not importable by $python"
elif [[ $torch_state != *True ]]; then
    record --step torch-cuda --status skipped --reason "torch ${torch_state% *} sees no CUDA device"
else
    for ((i = ${#batches[@]} - 1; i >= 0; i--)); do
        batch=${batches[i]}
        run_step "train-step-torch-cuda-$batch" 120 --section train_step --backend torch-cuda --key "$batch" --figures -- \
            "$python" tools/peers/torch_impala_step.py "${peer_workload[@]}" --batch "$batch" --device cuda || true
    done
fi

# 3. The rollout config end to end.
for b in "${gpu_backends[@]}"; do
    run_step "rollout-$b" 200 --section rollout --backend "$b" --figures -- \
        "$binary" bench rollout "$rollout_config" "${rollout_sets[@]}" --set "backend=$b" \
        --updates "$rollout_updates" --json || true
done

# 4. The rollout config's first update against flex's.
equality rollout-config "$rollout_config" 1 150 "${rollout_sets[@]}"

meta seconds "$SECONDS" --json
results report "$records" "$out"
