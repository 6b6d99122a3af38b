# Read the Docs: the same build as the GitHub Pages workflow (.github/workflows/pages.yml),
# for a fork that prefers to host there (README, "Hosting"). Read the Docs keeps nothing
# between builds, so each build runs every demo. Checked offline by `make check-config`.
version: 2

build:
  os: ubuntu-24.04
  tools:
    python: "3.11"
    nodejs: "22"
  commands:
    # Each page's "last updated" date is its source's last commit: fetch the whole history.
    - git fetch --unshallow || true
    # The README's command; PyTorch's CPU wheel index keeps the large CUDA build out.
    - make html TORCH_PIP_ARGS="torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu"
    - mkdir -p "$READTHEDOCS_OUTPUT"
    - cp -r docs/_build/html "$READTHEDOCS_OUTPUT/html"
