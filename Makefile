# The only way anyone runs things. `make run` and `make test` are the contract (README).
VENV    := .venv
BIN     := $(VENV)/bin
SHARED  ?= ../shared/data
HOST    ?= 127.0.0.1
PORT    ?= 8000
export MESA_SHADER_CACHE_DIR ?= $(CURDIR)/.mesa_cache
export DRJIT_LIBLLVM_PATH ?= /usr/lib/x86_64-linux-gnu/libLLVM-19.so

.PHONY: run test install install-dev data lint format vectors bench smoke

install:
	bash scripts/install.sh

install-dev:
	bash scripts/install.sh --dev

run: install
	$(BIN)/nbrdf serve --host $(HOST) --port $(PORT)

# data for tests and experiments: the local copy when present, else the public sources
data: install
	@if [ -d "$(SHARED)" ]; then $(BIN)/nbrdf data fetch --from "$(SHARED)"; else $(BIN)/nbrdf data fetch; fi

lint: install-dev
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: install-dev
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

vectors: install
	$(BIN)/nbrdf vectors

test: install-dev lint
	@if [ -d "$(SHARED)" ]; then $(BIN)/nbrdf data fetch --from "$(SHARED)"; fi
	$(BIN)/nbrdf vectors --check
	$(BIN)/python -m pytest -q --timeout=900
	node --test web/tests/
	$(BIN)/python scripts/smoke.py

# a new user's first run: fresh clone, `make run`, health, materials, render, page (scripts/smoke.py)
smoke: install-dev
	$(BIN)/python scripts/smoke.py

bench: install-dev data
	$(BIN)/nbrdf bench
