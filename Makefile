# pndmp: two commands do all set-up on a fresh Debian machine with Python 3.11+.
#   make demo   run the main end-to-end job (builds .venv on first use)
#   make test   run the test suite, hypothesis derandomised (builds .venv on first use)
#   make fuzz   run only the property tests, randomised, with 10x their examples
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
OUT ?= out
EXTRAS := test,sim,plot,bag,data,cli
# pytest workers (pytest-xdist); whole files go to one worker so that module fixtures run once
TEST_WORKERS ?= 2

.PHONY: test fuzz demo bench lint clean venv

venv: $(VENV)/.installed

$(VENV)/.installed: setup.py
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[$(EXTRAS)]"
	touch $@

test: venv
	$(PY) -m flake8 pndmp_core pndmp_perception pndmp_sim_bridge pndmp_ros pndmp_experiments pndmp_cli \
	    launch bench test
	# the docstring checks of ament_pep257 (test/ros/test_pep257.py), also where ament is absent
	$(PY) -m pydocstyle --convention=numpy --add-ignore=D100,D101,D102,D103,D104,D105,D106,D107 \
	    pndmp_ros launch test/ros
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile test

# hypothesis profile "fuzz" (test/conftest.py): random examples, max_examples x FUZZ_FACTOR
FUZZ_FACTOR ?= 10
fuzz: venv
	PNDMP_HYPOTHESIS_PROFILE=fuzz PNDMP_FUZZ_FACTOR=$(FUZZ_FACTOR) $(PY) -m pytest -q \
	    -n $(TEST_WORKERS) --dist loadfile -m hypothesis test

# the paper's headline experiment in simulation (detect, plan, DAgger until the bottle is
# moved without a collision), then the letters demo; --force: `make demo` may be re-run
demo: venv
	$(VENV)/bin/pndmp demo grasp --out $(OUT)/demo/grasp --force
	$(VENV)/bin/pndmp demo letters --out $(OUT)/demo/letters --force

bench: venv
	$(PY) -m pip install --quiet -e ".[$(EXTRAS),bench]"
	$(PY) bench/core.py
	$(PY) bench/sim.py
	$(PY) bench/dagger.py
	$(PY) bench/line_search.py
	# needs rclpy (a sourced ROS 2 Jazzy): otherwise it prints why it skips the ROS part
	$(PY) bench/ros_plan.py

clean:
	rm -rf $(VENV) $(OUT) *.egg-info
