"""Baselines for `wavewarp bench --baselines`: the same wave in Brian2 (C++ standalone and the
cython runtime) on the same cells, synapses and dt.

The Brian2 model is Eq. 1-3 and 7-8 as wavewarp runs the wave (noise, inhibition and the bump
off): adapting LIF cells with exponential-Euler integration, a summed synaptic current with the
supralinear gain of Eq. 3 over the count of active inputs (an input is active for `active_ms`
after its latest spike: a second, delayed pathway retires it), exciters on the target's cells
for their first 2 ms, and trace-based reverse STDP on every spike (d = -1). Delivery is
event-driven, which is Brian2's way. One difference: a weight change acts on the target's
current from the next spike on (wavewarp also corrects the current already flowing), which
costs Brian2 nothing extra. Brian2 simulates the model time that wavewarp's wave took.

Each measurement runs in its own process (Brian2's device is global state) and takes the best
of `repeats` runs; C++ compile time is reported apart. A failed build or run raises.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def brian2_available() -> bool:
    """Without importing it here: Brian2 runs in its own processes, and importing it into the
    bench's process would leave it a large heap for the garbage collector to walk during the
    timed waves."""
    import importlib.util

    return importlib.util.find_spec("brian2") is not None


def brian2_wave_seconds(data: dict, target: str, repeats: int = 3) -> tuple[float, float | None]:
    """(best wave run time, compile time or None) for Brian2 with `target` "cpp_standalone" or
    "cython" on the sheet in `data` (positions, pre, weight, exciters, duration_ms)."""
    with tempfile.TemporaryDirectory() as tmp:
        npz = Path(tmp) / "sheet.npz"
        np.savez(npz, positions=data["positions"], pre=data["pre"], weight=data["weight"],
                 exciters=data["exciters"], duration_ms=data["duration_ms"])
        proc = subprocess.run([sys.executable, __file__, str(npz), target, str(repeats), tmp],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"Brian2 {target} failed:\n{proc.stderr[-3000:]}")
        out = json.loads(proc.stdout.strip().splitlines()[-1])
    return out["run_s"], out.get("compile_s")


def _simulate(npz: str, target: str, repeats: int, workdir: str) -> dict:
    import brian2 as b2

    from wavewarp.model.params import ModelParameters

    d = np.load(npz)
    p = ModelParameters()
    n_, syn, st = p.neuron, p.synapse, p.stdp
    pos, pre = d["positions"], d["pre"]
    n, m = pre.shape
    post_idx = np.repeat(np.arange(n), m)
    src = pre.reshape(-1)
    ok = src >= 0
    duration = float(d["duration_ms"]) * b2.ms
    b2.prefs.codegen.target = "cython" if target == "cython" else "numpy"
    if target == "cpp_standalone":
        b2.set_device("cpp_standalone", build_on_run=False, directory=str(Path(workdir) / "standalone"))
        b2.prefs.devices.cpp_standalone.openmp_threads = 0
    b2.defaultclock.dt = n_.dt * b2.ms
    eqs = """
    du/dt = (u_rest - u + R * (i_syn - ca + i_ext)) / tau_m : volt (unless refractory)
    dca/dt = -ca / tau_ca : amp
    dS/dt = -S / tau_syn : amp
    i_syn = a_syn * tanh(b_syn * active) * S : amp
    i_ext = exc * int(t < exc_ms) : amp
    active : 1
    exc : amp
    """
    ns = dict(u_rest=n_.u_rest * b2.mV, R=n_.resistance * b2.Mohm, tau_m=n_.tau_m * b2.ms,
              tau_ca=n_.tau_ca * b2.ms, tau_syn=syn.tau_syn * b2.ms, a_syn=syn.a_syn, b_syn=syn.b_syn,
              exc_ms=p.wave.exciter_duration * b2.ms, ca_inc=n_.ca_increment * b2.nA,
              tau_stdp=st.tau * b2.ms, A_ij=st.amplitude_anticausal * b2.nA, A_ji=st.amplitude_causal * b2.nA,
              w_min=st.w_min * b2.nA, d=-1.0, active_ms=syn.active_ms * b2.ms)
    g = b2.NeuronGroup(n, eqs, threshold="u >= %r*mV" % n_.threshold,
                       reset="u = %r*mV; ca += ca_inc" % n_.u_reset, refractory=n_.refractory * b2.ms,
                       method="exponential_euler", namespace=ns)
    exc = np.zeros(n)
    exc[d["exciters"]] = p.wave.exciter_current
    g.exc = exc * b2.nA
    s = b2.Synapses(g, g, model="""
        w : amp
        tprev : second
        dapre/dt = -apre / tau_stdp : 1 (event-driven)
        dapost/dt = -apost / tau_stdp : 1 (event-driven)
        """, on_pre={
        "pre": """
            active_post += int(t - tprev > active_ms)
            tprev = t
            S_post += w
            w = clip(w - d * A_ij * apost, w_min, 1*amp)
            apre += 1
            """,
        "expire": "active_post -= int(abs(t - active_ms - tprev) < 0.5 * dt)",
    }, on_post="""
        w = clip(w + d * A_ji * apre, w_min, 1*amp)
        apost += 1
        """, delay={"expire": syn.active_ms * b2.ms}, namespace=ns)
    s.connect(i=src[ok], j=post_idx[ok])
    s.w = float(d["weight"]) * b2.nA
    s.tprev = -1e9 * b2.second
    mon = b2.SpikeMonitor(g)
    net = b2.Network(g, s, mon)
    result: dict = {"target": target}
    if target == "cpp_standalone":
        net.run(duration)
        t = time.perf_counter()
        b2.device.build(directory=str(Path(workdir) / "standalone"), compile=True, run=False)
        result["compile_s"] = time.perf_counter() - t
        times = []
        for _ in range(repeats):
            b2.device.run(directory=str(Path(workdir) / "standalone"))
            times.append(float(b2.device._last_run_time))  # the binary's own timing of the run
        result["run_s"] = min(times)
        result["spikes"] = int(mon.num_spikes)
    else:
        net.store()
        net.run(b2.defaultclock.dt)  # compiles the code objects
        times = []
        for _ in range(repeats):
            net.restore()
            t = time.perf_counter()
            net.run(duration)
            times.append(time.perf_counter() - t)
        result["run_s"] = min(times)
        result["spikes"] = int(mon.num_spikes)
    return result


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    print(json.dumps(_simulate(sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4])))
