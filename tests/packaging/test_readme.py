"""README.md is a user's guide whose every instruction works: its two set-up commands are
Makefile targets that do what it says, the shearbox commands and options it names exist,
the paths it names are in the repository, and its example case file loads without a
warning. It stays short (its results live in docs/, which it links), so a newcomer reads
it whole."""

from __future__ import annotations

import argparse
import re
import warnings
from pathlib import Path

from shearbox.model.case import load_case
from shearbox.cli import COMMANDS, make_parser

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text(encoding="utf-8")
#: a user's guide, not a results log: about a third of the results log it replaced (22 kB)
README_BUDGET_BYTES = 8_000


def blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", README, flags=re.DOTALL)


def subparsers() -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in make_parser()._actions
                  if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_the_readme_is_short():
    assert len(README.encode("utf-8")) <= README_BUDGET_BYTES


def test_the_two_set_up_commands_are_the_makefile_targets_it_describes():
    makefile = (ROOT / "Makefile").read_text(encoding="utf-8")
    first = blocks("bash")[0]
    targets = [line.split()[1] for line in first.splitlines() if line.startswith("make ")]
    assert targets == ["demo", "test"]
    for target in targets:
        assert re.search(rf"^{target}: setup$", makefile, flags=re.MULTILINE), target
    # the demo runs the case and writes the report where the README says
    assert re.search(r"^DEMO_DIR \?= runs/quick$", makefile, flags=re.MULTILINE)
    assert "shearbox run cases/quick.toml -o $(DEMO_DIR)" in makefile
    assert "shearbox report $(DEMO_DIR)" in makefile
    assert "runs/quick/report.md" in first


def test_every_command_and_option_it_names_exists():
    parsers = subparsers()
    every_option = {option for parser in parsers.values() for action in parser._actions
                    for option in action.option_strings}
    commands = blocks("bash")[1]
    for line in commands.splitlines():
        words = line.split("#")[0].split()
        assert words[0] == ".venv/bin/shearbox" and words[1] in COMMANDS, line
        options = {action_option for action in parsers[words[1]]._actions
                   for action_option in action.option_strings}
        for word in words[2:]:
            name = word.strip("[]")
            if name.startswith("--"):
                assert name in options, (line, name)
    for name in re.findall(r"(?<![\w-])--[a-z][a-z-]+", README):
        assert name in every_option, name


def test_every_path_it_names_is_in_the_repository():
    named = set(re.findall(r"\b((?:docs|cases|shearbox|sweeps|templates|custom_pair|tests)"
                           r"/[\w./-]*)", README))
    assert named
    missing = sorted(path for path in named if not (ROOT / path.rstrip(".")).exists())
    assert not missing, missing


def test_its_example_case_loads_without_a_warning(tmp_path):
    (example,) = blocks("toml")
    path = tmp_path / "my_case.toml"
    path.write_text(example, encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        case = load_case(path)
    assert case.warnings == ()
