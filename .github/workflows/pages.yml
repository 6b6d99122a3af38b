# Publishes the course site to GitHub Pages: builds it with the README's `make html` and
# deploys the result. A fork publishes its own copy by choosing "GitHub Actions" as the
# source in Settings -> Pages; nothing in this file names the repository (README, "Hosting").
# Checked offline by `make check-config` (check-jsonschema's vendored schema and actionlint).
name: Publish the course site

on:
  push:
    branches: [main]
  workflow_dispatch:

permissions:
  contents: read

# One deployment at a time; a newer push waits instead of cancelling a half-done deploy.
concurrency:
  group: pages
  cancel-in-progress: false

jobs:
  build:
    runs-on: ubuntu-24.04
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@v6
        with:
          # Each page's "last updated" date is its source's last commit: the whole history.
          fetch-depth: 0

      - id: python
        uses: actions/setup-python@v6
        with:
          python-version: "3.11"

      # The live lab's runtime (Pyodide) comes from npm; Chromium is not needed to build.
      - uses: actions/setup-node@v6
        with:
          node-version: "22"

      - id: pages
        uses: actions/configure-pages@v6

      # The virtual environment, keyed on everything that decides its contents.
      - id: venv
        uses: actions/cache@v5
        with:
          path: .venv
          key: venv-${{ runner.os }}-py${{ steps.python.outputs.python-version }}-${{ hashFiles('pyproject.toml', 'Makefile') }}

      # A fresh checkout makes pyproject.toml newer than the restored install stamp; the
      # cache key already says the environment matches it, so do not reinstall.
      - if: steps.venv.outputs.cache-hit == 'true'
        run: touch .venv/.installed

      # What the gallery scripts and theory notebooks computed: sphinx-gallery reruns a script
      # only when it changed and myst-nb a notebook only when its code changed, so a prose edit
      # reruns nothing. A change to the package or the Sphinx extensions can change every
      # output: it is in the key's first part, which restore-keys keeps, so no stale output
      # of another version of the package is ever restored.
      - uses: actions/cache@v5
        with:
          path: |
            docs/auto_examples
            docs/_build/.jupyter_cache
          key: outputs-${{ runner.os }}-${{ hashFiles('pyproject.toml', 'cbfdocs/**', 'docs/_ext/**') }}-${{ hashFiles('gallery/**', 'docs/**/*.md') }}
          restore-keys: |
            outputs-${{ runner.os }}-${{ hashFiles('pyproject.toml', 'cbfdocs/**', 'docs/_ext/**') }}-

      - name: Build the site (make html)
        env:
          # Where the site will live, and the repository its "source" buttons link to
          # (docs/_ext/hosting.py reads both).
          CBFDOCS_BASEURL: ${{ steps.pages.outputs.base_url }}
          CBFDOCS_REPOSITORY_URL: ${{ github.server_url }}/${{ github.repository }}
          CBFDOCS_REPOSITORY_BRANCH: ${{ github.ref_name }}
        # PyTorch's CPU wheel index: plain torch==2.13.0 would pull the large CUDA build.
        run: make html TORCH_PIP_ARGS="torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu"

      - uses: actions/upload-pages-artifact@v4
        with:
          path: docs/_build/html

  deploy:
    needs: build
    runs-on: ubuntu-24.04
    timeout-minutes: 10
    permissions:
      pages: write
      id-token: write
    environment:
      name: github-pages
      url: ${{ steps.deployment.outputs.page_url }}
    steps:
      - id: deployment
        uses: actions/deploy-pages@v5
