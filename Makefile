# emonav: the two commands a newcomer needs are `make demo` and `make test`; both set up
# everything first (Debian packages, .venv, the build).
VENV      := .venv
PY        := $(VENV)/bin/python
BIN       := $(VENV)/bin
CPP_BUILD := build/cpp
OUT       := out
CXX_SOURCES := $(wildcard cpp/include/emonav/*.hpp cpp/src/*.cpp cpp/src/*.hpp bindings/*.cpp \
                 bindings/*.hpp tests/cpp/*.cpp tests/cpp/*.hpp examples/*.cpp benchmarks/*.cpp)

.PHONY: setup test demo lint cpp-test py-test sanitize bench fuzz soak stubs format clean

setup:
	@scripts/setup.sh

demo: setup
	$(BIN)/emonav demo --out $(OUT)

test: setup lint cpp-test py-test

cpp-test: setup
	$(BIN)/cmake -S . -B $(CPP_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DEMONAV_WERROR=ON \
	  -DCMAKE_MAKE_PROGRAM=$(abspath $(BIN)/ninja) > $(CPP_BUILD).configure.log 2>&1 \
	  || { cat $(CPP_BUILD).configure.log; exit 1; }
	$(BIN)/cmake --build $(CPP_BUILD)
	$(BIN)/ctest --test-dir $(CPP_BUILD) --output-on-failure

py-test: setup
	$(BIN)/pytest

# The C++ tests and examples under AddressSanitizer + UndefinedBehaviorSanitizer (the `sanitize`
# preset of CMakePresets.json, build/sanitize): any finding fails the run.
sanitize: setup
	mkdir -p build
	PATH=$(abspath $(BIN)):$$PATH $(BIN)/cmake --preset sanitize > build/sanitize.configure.log 2>&1 \
	  || { cat build/sanitize.configure.log; exit 1; }
	PATH=$(abspath $(BIN)):$$PATH $(BIN)/cmake --build --preset sanitize
	$(BIN)/ctest --preset sanitize

lint: setup
	$(BIN)/ruff check python tests benchmarks examples scripts
	$(BIN)/ruff format --check python tests benchmarks examples scripts
	$(BIN)/mypy
	$(BIN)/clang-format --dry-run --Werror $(CXX_SOURCES)
	$(PY) scripts/stubs.py --check

# Regenerate python/emonav/_core.pyi and docs/parameters.md from the built extension (`make lint`
# checks both are current).
stubs: setup
	$(PY) scripts/stubs.py

format: setup
	$(BIN)/ruff format python tests benchmarks examples scripts
	$(BIN)/ruff check --fix python tests benchmarks examples scripts
	$(BIN)/clang-format -i $(CXX_SOURCES)

bench: setup
	$(BIN)/emonav bench perf --json $(OUT)/bench_perf.json

# The long fuzzing profile: 10,000 cases per public entry point (make test runs 40 of each).
fuzz: setup
	EMONAV_FUZZ=long $(BIN)/pytest -q tests/py/test_fuzz.py

# Memory and step time over 100,000 Navigator steps with people coming and going.
soak: setup
	$(BIN)/emonav bench soak --json $(OUT)/bench_soak.json

clean:
	rm -rf build $(OUT) $(VENV) *.egg-info
