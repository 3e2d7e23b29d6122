#!/usr/bin/env bash
# Builds the Python module `fivebar` into a virtualenv at .venv and runs its pytest suite.
# Works on a fresh clone with only python3 (>= 3.10) and cargo: everything else comes from PyPI.
set -euo pipefail
cd "$(dirname "$0")/.."

python=${PYTHON:-python3}
venv=.venv
if [ ! -x "$venv/bin/python" ]; then
    "$python" -m venv "$venv"
fi
py="$venv/bin/python"

# Quiet installs keep CI logs readable; pip still prints errors. mypy is for stubtest, which
# checks the type stubs against the compiled module.
"$py" -m pip install --quiet --disable-pip-version-check --upgrade pip
"$py" -m pip install --quiet --disable-pip-version-check -c scripts/python-constraints.txt \
    "numpy>=1.21" "pytest>=7" "hypothesis>=6" "mcap>=1.1" "mcap-protobuf-support>=0.5" "protobuf>=4" "jsonschema>=4" "matplotlib>=3.5" \
    "mypy>=2" "pandas>=1.3" "tqdm>=4" "dask>=2022.1" "distributed>=2022.1" "ray>=2.40"
# maturin comes in through the build backend (pyproject.toml); the wheel is built in
# release mode against the workspace's target/ directory, so a rebuild is incremental.
"$py" -m pip install --disable-pip-version-check --force-reinstall --no-deps ./crates/fivebar-py

# The Rust side of the Rust-equals-Python comparison, computed now from the same sources.
export FIVEBAR_REFERENCE="$PWD/target/python-reference.json"
FIVEBAR_REFERENCE_OUT="$FIVEBAR_REFERENCE" cargo test --quiet -p fivebar-py --test reference_values

"$py" -m pytest crates/fivebar-py/tests "$@"
