"""benchmarks/gpu_check.py on the CPU: the tests section's reading of pytest's output, and the
profile section's dry run (host clocks) on a small plan and wave."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _gpu_check():
    spec = importlib.util.spec_from_file_location("gpu_check_under_test", ROOT / "benchmarks" / "gpu_check.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


GPU_LOG = """\
E        DESIRED: array([[0.00302 , 0.00302 , 0.00302 , ..., 0.00302 , 0.00302 , 0.00302 ],
E              [0.00306 , 0.716237, 0.00306 , ..., 0.00306 , 0.00306 , 0.00306 ],...

tests/test_fused.py:145: AssertionError
=========================== short test summary info ============================
FAILED tests/test_fused.py::test_the_same_spikes_in_every_phase[three-targets-cuda:0]
FAILED tests/test_fused.py::test_the_forgetting_term_runs_after_the_synapses_of_a_step[cuda:0]
2 failed, 82 passed, 705 deselected in 67.24s (0:01:07)
site-packages/pytest_benchmark/logger.py:44: PytestBenchmarkWarning: Benchmarks are automatically disabled because xdist plugin is active.Benchmarks cannot be performed reliably in a parallelized environment.
  warner(PytestBenchmarkWarning(text))
"""
"""The end of the CUDA tests' log of the visit at a8905c7 (gpu/results/20261224-h200-a8905c7-pytest.txt):
the summary line is not the last."""


def test_the_summary_line_is_found_wherever_it_is():
    counts = _gpu_check().pytest_counts
    assert counts(GPU_LOG) == {"passed": 82, "failed": 2, "skipped": 0,
                               "summary": "2 failed, 82 passed, 705 deselected in 67.24s (0:01:07)"}
    framed = "test_a.py ..s.E\n=== 1 failed, 3 passed, 1 skipped, 2 errors, 4 warnings in 1.50s ===\n"
    assert counts(framed)["passed"] == 3 and counts(framed)["failed"] == 3 and counts(framed)["skipped"] == 1
    assert counts("....\n12 passed in 3.01s\n") == {"passed": 12, "failed": 0, "skipped": 0,
                                                    "summary": "12 passed in 3.01s"}
    # a failure's own text that mentions counts is not a summary; nor is a run that never ended
    cut = "E   assert '2 failed' == '3 passed'\nthe CUDA tests did not finish in 300.0 s"
    assert counts(cut) == {"passed": 0, "failed": 0, "skipped": 0, "summary": ""}
    assert counts("no tests ran in 0.02s")["summary"] == "no tests ran in 0.02s"


def test_the_profile_section_runs_on_the_cpu(tmp_path):
    """A dry run with host clocks: each phase of the plan and the wave, every kernel timed, its
    stage's counters beside it, and the timed and counted runs the same plan."""
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "gpu_check.py"), "--out", str(tmp_path),
                           "--sections", "profile", "--device", "cpu", "--profile-scenario", "tests/data/tiny.toml",
                           "--profile-cells", "1024", "--profile-steps", "300", "--name", "p.json"],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "integrate_cells" in proc.stdout and "GB/s" in proc.stdout  # the table
    doc = json.loads((tmp_path / "p.json").read_text())
    assert "failed" not in doc, doc.get("failed")
    prof = doc["profile"]
    plan, wave = prof["plan"], prof["wave"]
    assert plan["same_plan_timed_and_counted"] and wave["same_first_spikes_timed_and_default"]
    phases = plan["phases"]
    assert set(phases) == {"explore", "wave", "navigate"}
    assert phases["explore"]["timed_steps"] == 300 < phases["explore"]["steps"]  # the rest under the default loop
    assert set(phases["explore"]["kernels"]) == {"integrate_cells", "accumulate_coactivity", "end_step"}
    assert set(phases["wave"]["kernels"]) == {"integrate_cells", "propagate_spikes", "end_step"}
    for ph in list(phases.values()) + [wave["phases"]["wave"]]:
        assert set(ph["work_per_step"]) == {"cells_integrated", "synapses_visited", "atomics", "bytes_moved"}
        for name, k in ph["kernels"].items():
            assert k["us_per_step"] > 0 and k["bytes"] > 0 and k["gb_per_s"] > 0, name
    assert phases["explore"]["kernels"]["integrate_cells"]["cells"] == 500  # tiny's cells, dense
    assert phases["explore"]["kernels"]["accumulate_coactivity"]["window_entries"] > 0
    assert wave["phases"]["wave"]["steps"] == wave["steps"] > 0
    assert 0 < wave["phases"]["wave"]["kernels"]["integrate_cells"]["cells"] < wave["cells"]  # the lazy path
