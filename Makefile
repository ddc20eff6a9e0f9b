# langgrasp: two commands on a fresh machine — `make bench` and `make test`.
SHELL := /bin/bash
CARGO ?= cargo
OUT ?= results/render

.PHONY: deps build bench test lint fmt clippy profile clean-deps

# Fetch MuJoCo, ONNX Runtime and the language model (pinned, checksummed) into .deps/.
deps:
	@python3 scripts/fetch_deps.py

build: deps
	$(CARGO) build --release --locked

# The main job: every committed scene × instruction × method, judged in MuJoCo; tables under
# results/<UTC timestamp>/ (set BENCH_OUT to choose the folder).
bench: build
	./target/release/langgrasp bench $(if $(BENCH_OUT),--out $(BENCH_OUT),)

# Unit and integration tests (real MuJoCo, real ONNX Runtime, real models).
test: deps
	$(CARGO) test --locked

# Rendering and physics speed (see README "Speed").
profile: build
	./target/release/langgrasp render --out $(OUT) --profile
	./target/release/langgrasp robot ik-bench

fmt:
	$(CARGO) fmt --check

clippy: deps
	$(CARGO) clippy --locked --all-targets -- -D warnings

lint: fmt clippy

clean-deps:
	rm -rf .deps
