"""Several `shearbox run --tests ...` processes share one run folder and rewrite its JSON
files at the same moment; no writer may trip over another's temporary file."""

import json
from concurrent.futures import ThreadPoolExecutor

from shearbox import paths


def test_concurrent_writers_of_one_file(tmp_path):
    target = tmp_path / "case.json"

    def write(writer):
        for i in range(200):
            paths.write_atomically(target, json.dumps({"writer": writer, "i": i}) + "\n")

    with ThreadPoolExecutor(4) as pool:
        list(pool.map(write, range(4)))     # re-raises a writer's error here
    assert json.loads(target.read_text())["i"] == 199   # whole, never half a file
    assert [p.name for p in tmp_path.iterdir()] == ["case.json"]   # no temporary left
