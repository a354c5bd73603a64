# hra task runner. `just --list` shows the recipes.

# Train with a config from configs/ (e.g. `just train minigrid-multiroom --set backend=ndarray`).
train NAME *ARGS:
    cargo run --release --bin hra -- train configs/{{NAME}}.json {{ARGS}}

# Evaluate a run's newest checkpoint (e.g. `just eval runs/X --levels test --json`).
eval RUN *ARGS:
    cargo run --release --bin hra -- eval {{RUN}} {{ARGS}}

# Learning curves of one or more runs (e.g. `just plot runs/A runs/B --out curves.png`).
plot *ARGS:
    cargo run --release --bin hra -- plot {{ARGS}}

# Import procgen's own pictures into the user's cache (the pinned procgen 0.10.7 wheel, fetched with
# pip; `--wheel FILE` to pass a downloaded one). The procgen-* configs draw with them
# (env.art = "procgen"); HRA_CACHE_DIR overrides the cache (default ~/.cache/hra).
procgen-assets *ARGS:
    cargo run --release --bin hra -- env assets procgen {{ARGS}}

# Train on the wgpu backend (GPU, or lavapipe without one); builds Burn's wgpu stack (slow).
train-wgpu NAME *ARGS:
    cargo run --release --features wgpu --bin hra -- train configs/{{NAME}}.json --set backend=wgpu {{ARGS}}

# Train on the cuda backend (NVIDIA GPU); builds Burn's CUDA stack, and its first build downloads a
# prebuilt LLVM from GitHub for cubecl-cuda (slow; docs/burn.md §10).
train-cuda NAME *ARGS:
    cargo run --release --features cuda --bin hra -- train configs/{{NAME}}.json --set backend=cuda {{ARGS}}

# The test suite CI runs (.ci/run calls the same command). The wgpu smoke test needs a Vulkan
# device: a GPU driver, or `apt-get install -y mesa-vulkan-drivers` (lavapipe) on a CPU machine.
test:
    cargo test --workspace --features wgpu

# The tests without the wgpu backend (a much faster first build).
test-cpu:
    cargo test --workspace

# The Python package's tests CI runs (issue 27): `pip install ./crates/hra-py` (maturin builds the
# abi3 wheel from this clone) into a fresh venv with gymnasium, numpy and pytest, then pytest on
# crates/hra-py/tests. Needs python3 with venv and network to PyPI; VENV picks the venv's place.
test-python VENV="target/hra-py-venv":
    python3 -m venv --clear {{VENV}}
    CARGO_TARGET_DIR="$PWD/target/hra-py" {{VENV}}/bin/pip install --quiet ./crates/hra-py gymnasium numpy pytest
    # The import test runs end to end where `just procgen-assets` left procgen's wheel in the cache.
    for wheel in "${HRA_CACHE_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/hra}"/downloads/procgen-0.10.7-*.whl; do \
        if [ -z "${HRA_PROCGEN_WHEEL:-}" ] && [ -f "$wheel" ]; then export HRA_PROCGEN_WHEEL="$wheel"; fi; \
    done; \
    {{VENV}}/bin/python -m pytest crates/hra-py/tests -q

# The learning test CI runs: MultiRoom-N2-S4 in release must reach its bar within 300k steps
# (about 20 s once built). HRA_LEARNING_SEED=S picks another seed.
test-learning:
    HRA_SLOW_TESTS=1 cargo test --release --test train_cli learns_multiroom_n2_s4_within_300k_steps -- --nocapture

# The Slurm tests CI runs: a single-node Slurm (installed from Debian when missing; needs root or
# sudo) runs the array that `hra sweep --emit slurm` writes for a 2 × 2 tiny grid, and a task
# interrupted three ways (scontrol requeue, its time-limit warning, a SIGKILL before its first
# checkpoint) must finish as the uninterrupted run (about 2 minutes more).
test-slurm:
    cargo build --release --bin hra
    tests/slurm/sweep_on_slurm.sh target/release/hra
    tests/slurm/requeue_on_slurm.sh target/release/hra

# Slow learning tests as well (minutes to hours on 2 cores).
test-slow:
    HRA_SLOW_TESTS=1 cargo test --workspace --release

# Formatting, lints (warnings are errors) and docs.
lint:
    cargo fmt --all -- --check
    cargo clippy --workspace --all-targets --features wgpu -- -D warnings
    RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --features wgpu

# A sweep file from sweeps/ (e.g. `just sweep fig7-fourrooms-hra --jobs 2`); docs/experiments.md.
sweep NAME *ARGS:
    cargo build --release --bin hra
    target/release/hra sweep sweeps/{{NAME}}.json {{ARGS}}

# rliable's statistics over the run directories under DIR (e.g. `just report runs/fig7-fourrooms`),
# written to DIR/report/ (report.json, report.md and the plots); docs/report.md.
report DIR *ARGS:
    cargo build --release --bin hra
    target/release/hra report $(find {{DIR}} -mindepth 1 -maxdepth 1 -type d ! -name report | sort) --out {{DIR}}/report {{ARGS}}

# Criterion benchmarks of every crate (hra-core's GAE kernel, env stepping, ...).
bench *ARGS:
    cargo bench --workspace {{ARGS}}

# What target/gpu-bundle/ holds: the hra binary under the lean `gpu-check` profile with FEATURES,
# xz-compressed; this machine's Vulkan loader (Debian's libvulkan1) and, in libs/, the other
# shared libraries the binary needs beyond glibc and libstdc++, which tools/gpu/check.sh uses only
# where the GPU machine has none; manifest.json (features, commit, sizes). Bring that folder and
# the working tree to the GPU machine and run `tools/gpu/check.sh --bundle target/gpu-bundle`.
# The GPU check's bundle in target/gpu-bundle/ (docs/gpu.md; `just gpu-bundle wgpu` without cuda).
gpu-bundle FEATURES="wgpu,cuda":
    #!/usr/bin/env bash
    set -euo pipefail
    cargo build --profile gpu-check --features {{FEATURES}} --bin hra
    binary="${CARGO_TARGET_DIR:-target}/gpu-check/hra"
    bundle=target/gpu-bundle
    rm -rf "$bundle" && mkdir -p "$bundle"
    xz -T0 -6 -c "$binary" > "$bundle/hra.xz"
    loader=/usr/lib/x86_64-linux-gnu/libvulkan.so.1
    if [ -f "$loader" ]; then
        cp -L "$loader" "$bundle/libvulkan.so.1"
    else
        echo "gpu-bundle: $loader is missing (apt-get install libvulkan1); the bundle has no Vulkan loader" >&2
    fi
    # Shared libraries the binary needs beyond glibc, libstdc++ and libgcc (a cuda build's LLVM
    # links libz and libzstd), for a GPU machine without them.
    mkdir -p "$bundle/libs"
    ldd "$binary" | awk '$3 ~ /^\// {print $1, $3}' | while read -r name path; do
        case "$name" in
            libc.so*|libm.so*|libdl.so*|libpthread.so*|librt.so*|libgcc_s.so*|libstdc++.so*|ld-linux*) ;;
            *) cp -L "$path" "$bundle/libs/$name" ;;
        esac
    done
    dirty=$(if [ -n "$(git status --porcelain --untracked-files=no)" ]; then echo true; else echo false; fi)
    python3 - "$binary" "$bundle" "{{FEATURES}}" "$(git rev-parse HEAD)" "$dirty" "$(rustc --version)" <<'PY'
    import hashlib, json, os, re, sys, time
    binary, bundle, features, commit, dirty, rustc = sys.argv[1:]
    data = open(binary, 'rb').read()
    # The newest glibc symbol version the binary needs: the GPU machine's glibc must be as new.
    glibc = max(re.findall(rb'GLIBC_(\d+)\.(\d+)', data) or [(b'0', b'0')], key=lambda v: (int(v[0]), int(v[1])))
    files = sorted(os.path.relpath(os.path.join(d, f), bundle) for d, _, fs in os.walk(bundle) for f in fs)
    manifest = {'features': features.split(','), 'profile': 'gpu-check', 'commit': commit,
                'uncommitted_changes': dirty == 'true', 'rustc': rustc,
                'built': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime()),
                'glibc_needed': f'{int(glibc[0])}.{int(glibc[1])}',
                'binary_bytes': len(data), 'binary_sha256': hashlib.sha256(data).hexdigest(),
                'files': {f: os.path.getsize(os.path.join(bundle, f)) for f in files}}
    json.dump(manifest, open(os.path.join(bundle, 'manifest.json'), 'w'), indent=1)
    mib = lambda n: f'{n / 2**20:.1f} MiB'
    print(f"gpu-bundle: {bundle}: hra {mib(len(data))} ({features}), compressed {mib(manifest['files']['hra.xz'])}; "
          f"{mib(sum(manifest['files'].values()))} in all, glibc >= {manifest['glibc_needed']}")
    PY

# A Python with PyTorch for the peers in tools/peers/ (about 1 GB download).
peer-venv:
    python3 -m venv peer && peer/bin/pip install torch numpy

# hra bench against PyTorch, alternating, 3 rounds per case (docs/performance.md); e.g.
# `just bench-vs-torch --cases train:64:256:2 --kernels burn`.
bench-vs-torch *ARGS:
    cargo build --release --bin hra
    python3 tools/peers/compare.py --python peer/bin/python {{ARGS}}
