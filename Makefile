# The two commands that do everything on a fresh machine:
#   make demo   installs what it needs, builds every FMU into dist/, runs the demonstration scripts into out/
#   make test   installs what it needs and runs every check: lint, Rust tests, the generated-file check, pytest
# and: make fmus (dist/ only), make xml (regenerate modelDescriptions/), make lint, make wheel, make docs,
# make bench, make fuzz, make clean. `make deps` is the only target that may call apt, and only for a
# Debian package that is missing (tools/scripts/install-deps.sh).

PY := .venv/bin/python
PACK := cargo run --quiet --release -p fmu-pack --

.PHONY: all deps build-deps fmus xml demo sweep wheel docs lint test test-rust test-python bench fuzz clean

all: fmus

deps:
	@bash tools/scripts/install-deps.sh

# What building the Rust crates needs (libclang for fmi-sys's bindgen), nothing else.
build-deps:
	@bash tools/scripts/install-deps.sh --build-only

fmus: deps
	$(PACK) build --out dist
	# the demonstration vehicle as an SSP archive and as one FMU (fmpy's container, from .venv)
	$(PACK) system tools/systems/DemoVehicle.json --out dist

xml: build-deps
	$(PACK) xml

# The Python wheel dist/impact_fmu-<version>-py3-none-<platform>.whl: every FMU
# (and SSP) of dist/ and the catalogue below, found by name (impact_fmu.path,
# the impact-fmu command); hatchling (pinned in tools/wheel/pyproject.toml)
# builds it through tools/wheel/hatch_build.py.
wheel: fmus
	rm -f dist/impact_fmu-*.whl
	$(PY) -m pip wheel --no-deps --disable-pip-version-check -q -w dist tools/wheel

# The browsable catalogue of dist/ (every block's page, an index by library,
# a search box): dist/docs/index.html.
docs: fmus
	$(PY) tools/docs-site/docs_site.py --dist dist --out dist/docs

demo: fmus
	$(PY) tools/demo/engine_scenario.py --out out
	$(PY) tools/demo/pm_efficiency_map.py --out out
	$(PY) tools/demo/pulsed_power_sequence.py --out out
	$(PY) tools/demo/induction_dol_start.py --out out
	$(PY) tools/demo/vehicle_mission.py --out out

# The demonstration vehicle's design sweep (battery cellsParallel x engine ratedPower x two missions) on
# Dask distributed: a LocalCluster, or SWEEP_ARGS="--scheduler ADDRESS" for an existing cluster.
sweep: fmus
	$(PY) tools/demo/sweep.py --out out $(SWEEP_ARGS)

# The style the tools enforce: rustfmt.toml's format, clippy with every warning an error, and rustdoc
# without warnings.
lint: build-deps
	cargo fmt --all --check
	cargo clippy --workspace --all-targets --release --quiet -- -D warnings
	RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet

test-rust: build-deps
	cargo test --workspace --release
	$(PACK) xml --check

test-python: fmus
	$(PY) -m pytest -q tests

test: lint test-rust test-python

# Step cost of every FMU through the C ABI, direct Rust, and fmpy (prints a
# table and writes docs/benchmarks.md). Not part of `make test`.
bench: fmus
	bash tools/fmu-bench/run.sh

# The long fuzz of FMI call sequences (a short run is part of `make test`).
fuzz: fmus
	bash tools/fmu-fuzz/run.sh --long

clean:
	rm -rf dist out target/fmu-pack
