# shearbox: every target does the set-up it needs on a fresh Debian bookworm machine.
#   make demo   run the quick case end to end (pack, compact, shear, analyse, report)
#   make test   run the test suite
#   make setup  system packages, the engine (lmp_shearbox) and .venv/ only

SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
CACHE ?= $(or $(XDG_CACHE_HOME),$(HOME)/.cache)/shearbox
BUILD := build/custom_pair
ENGINE := $(BUILD)/lmp_shearbox
DEMO_DIR ?= runs/quick
JOBS ?= 2

# Debian packages: LAMMPS and its development files, MPI, the C++ tool chain, what
# unpacking the LAMMPS source package needs, and SLURM with munge (the test suite starts a
# single-node cluster of them for `shearbox run --executor slurm`; no daemon is enabled);
# ffmpeg encodes the MP4 films of `shearbox movie` (docs/visualise.md); liggghts is the
# second engine ([engine] name = "liggghts", shearbox/engines/liggghts.py).
DEBIAN_PACKAGES := lammps liblammps-dev openmpi-bin libopenmpi-dev cmake g++ make dpkg-dev xz-utils \
                   slurmctld slurmd slurm-client munge ffmpeg
# installed without their recommendations (liggghts recommends ParaView: ~170 packages)
DEBIAN_PACKAGES_BARE := liggghts

.PHONY: setup system-deps engine venv demo test bench docs-quick docs-maru2019-cs docs-engines clean

setup: system-deps engine venv

system-deps:
	@missing=""; for p in $(DEBIAN_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	bare=""; for p in $(DEBIAN_PACKAGES_BARE); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || bare="$$bare $$p"; \
	done; \
	if [ -n "$$missing$$bare" ]; then apt-get update -qq; fi; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	fi; \
	if [ -n "$$bare" ]; then \
	  echo "installing Debian packages without recommendations:$$bare"; \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$bare; \
	fi

engine: system-deps
	@src=$$(bash custom_pair/fetch_lammps_source.sh "$(CACHE)") && \
	cmake -S custom_pair -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DLAMMPS_SOURCE_DIR="$$src" >/dev/null && \
	cmake --build $(BUILD) -j 2

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)

venv: $(VENV)/bin/python engine
	$(VENV)/bin/pip install -q --upgrade pip
	$(VENV)/bin/pip install -q -e '.[test]'
	ln -sf "$(CURDIR)/$(ENGINE)" $(VENV)/bin/lmp_shearbox

demo: setup
	$(VENV)/bin/shearbox run cases/quick.toml -o $(DEMO_DIR) --jobs $(JOBS)
	$(VENV)/bin/shearbox analyze $(DEMO_DIR)
	$(VENV)/bin/shearbox report $(DEMO_DIR)
	@echo "report: $(DEMO_DIR)/report.md"

test: setup
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" $(VENV)/bin/pytest -q

# The committed docs/quick/ report: serial (one MPI rank), so it is reproducible exactly
# (a packing on 2 ranks takes another, equally valid, trajectory).
QUICK_DOCS := runs/quick-docs
docs-quick: setup
	rm -rf $(QUICK_DOCS)
	$(VENV)/bin/shearbox run cases/quick.toml -o $(QUICK_DOCS) --jobs 1
	$(VENV)/bin/shearbox analyze $(QUICK_DOCS)
	$(VENV)/bin/shearbox report $(QUICK_DOCS) --run-command "make docs-quick  # = shearbox run cases/quick.toml -o $(QUICK_DOCS) --jobs 1"
	rm -rf docs/quick && mkdir -p docs/quick && cp $(QUICK_DOCS)/report.md $(QUICK_DOCS)/*.png docs/quick/

# docs/results/maru2019.md: the study redone to the critical state (about half an hour
# of one core a test, resumable). The Hertz/Mindlin and smooth-wall cases take the
# specimens of maru2019_cs over; each folder's report goes to docs/results/<case>/, the
# page's figures and tables to docs/results/maru2019_figures/.
# The size cases (the paper's 2000 discs, the count series with the box scaled) pack their
# own specimens and go to the page's size figure (--sizes).
CS_CASES := maru2019_cs maru2019_cs_hertz maru2019_cs_hertz_s23 maru2019_cs_smooth maru2019_power15
SIZE_CASES := maru2019_cs_n2000 maru2019_cs_n3000 maru2019_cs_n6000
docs-maru2019-cs: setup
	for c in $(CS_CASES) $(SIZE_CASES); do \
	  specimens=""; case " $(CS_CASES) " in *" $$c "*) [ "$$c" != maru2019_cs ] && [ -d runs/maru2019_cs/specimens ] && specimens="--specimens-from runs/maru2019_cs";; esac; \
	  $(VENV)/bin/shearbox run cases/$$c.toml -o runs/$$c --jobs $(JOBS) $$specimens && \
	  $(VENV)/bin/shearbox analyze runs/$$c && \
	  $(VENV)/bin/shearbox report runs/$$c && \
	  rm -rf docs/results/$$c && mkdir -p docs/results/$$c && \
	  cp runs/$$c/report.md runs/$$c/*.png runs/$$c/results.csv runs/$$c/phi.csv docs/results/$$c/ || exit 1; \
	done
	$(VENV)/bin/python bench/maru2019_page.py $(addprefix runs/,$(CS_CASES)) -o docs/results/maru2019_figures \
	  --sizes $(addprefix runs/,$(SIZE_CASES))

# docs/results/engines/: the cross-engine check (docs/engines.md): specimens 1-2 of
# maru2019_cs (run that first) at 200 and 400 kPa on LIGGGHTS and on LAMMPS's built-in
# spring, and LAMMPS's Hertz/Mindlin on specimen 2 (resumable; about half an hour a test)
ENGINE_CASES := maru2019_cs_liggghts maru2019_cs_hertz_liggghts maru2019_cs_builtin
docs-engines: setup
	for c in $(ENGINE_CASES); do \
	  $(VENV)/bin/shearbox run cases/$$c.toml -o runs/$$c --jobs $(JOBS) --specimens-from runs/maru2019_cs || exit 1; \
	done
	$(VENV)/bin/shearbox run cases/maru2019_cs_hertz_s23.toml -o runs/maru2019_cs_hertz_s23 --jobs $(JOBS) \
	  --specimens-from runs/maru2019_cs --tests 'n1500-s2-hertz_mindlin-200kpa' 'n1500-s2-hertz_mindlin-400kpa'
	$(VENV)/bin/python bench/engines_page.py runs/maru2019_cs runs/maru2019_cs_builtin runs/maru2019_cs_liggghts \
	  runs/maru2019_cs_hertz runs/maru2019_cs_hertz_s23 runs/maru2019_cs_hertz_liggghts -o docs/results/engines

bench: setup
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" $(VENV)/bin/python bench/bench_laws.py

clean:
	rm -rf build $(VENV)
