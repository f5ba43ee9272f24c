"""Baselines for `wavewarp bench --baselines` and the agreement check: the same wave in Brian2
(C++ standalone, the cython or the numpy runtime) on the same cells, synapses, weights,
exciters and dt. This is the one place Brian2's model is written; the bench times it and
`tests/test_brian2_agreement.py` compares it spike for spike with wavewarp's wave.

The model, as wavewarp runs the wave (d = -1, noise, inhibition and the sensory bump off):

- Eq. 1, `tau_m du/dt = -(u - u_r) + R (i_syn + i_ext - i_Ca)`: i_sens is the exciters' current
  `i_ext` (on the target's cells from their onset step for the exciter's steps), i_ns = 0 (noise
  off) and i_inh = 0 (Eq. 4-6 are gated off in the wave, a_inh = 0). Exponential Euler over each
  step with the inputs held at their values at its start, as wavewarp integrates. A spike when
  u >= threshold; u is reset and held there for `refractory_steps` steps after the spike's step
  (Brian2 counts its refractory time from the spike's own step, so the period passed is one
  step longer).
- Eq. 2, `tau_Ca di_Ca/dt = -i_Ca`, and every spike adds `ca_increment` to i_Ca.
- Eq. 3, `i_syn = a_syn tanh(b_syn sum_j H(i_j)) sum_j w_j i_j`: every i_j jumps by 1 at its
  presynaptic spike and decays with tau_syn, so `S = sum_j w_j i_j` is one variable per cell
  (`dS/dt = -S / tau_syn`, `S += w` on each spike, felt from the next step). H(i_j) = 1 for
  `active_steps` steps after the latest spike of j (wavewarp's `synapse.active_fraction`): a
  spike that was not within that window of the previous one adds 1 to `inputs_active`, and a second,
  delayed pathway takes it away again unless a newer spike came.
- Eq. 7, `dw_ji/dt = a + d [S_i(t) int a_ij(s) S_j(t - s) ds + S_j(t) int a_ji(s) S_i(t - s) ds]`
  with a = 0 and d = -1, event-driven: on a presynaptic spike `w -= d A_ij apost`, on a
  postsynaptic one `w += d A_ji apre`, clipped below at w_min, where apre and apost are the
  spike traces (each spike adds 1, decaying with tau_stdp).
- Eq. 8, the windows `a_ji(-s) = A_ji exp(s / tau)` (s <= 0: pre before or with post, causal)
  and `a_ij(s) = -A_ij exp(-s / tau)` (s > 0): Brian2 runs the presynaptic pathway of a step
  before the postsynaptic one, so a postsynaptic spike sees this step's presynaptic spike (s = 0
  is causal) and a presynaptic spike only earlier postsynaptic ones, as wavewarp orders them.
- Eq. 9 (the SVF) is not simulated: the comparison draws it from each side's weight changes.

Brian2's schedule in one step: state update (Eq. 1-3 and the exciters), threshold, synaptic
pathways (delivery and Eq. 7-8 on presynaptic spikes, the active window's end, Eq. 7-8 on
postsynaptic spikes), reset (u and Eq. 2's jump).

One difference by design. Eq. 3 sums w_j(t) i_j(t) with the weight of the moment: wavewarp adds
`dw * i_j` to the target's summed current the moment a weight changes (kernels/stdp.py,
kernels/synapse.py), while Brian2's way, `S += w` at delivery, lets a changed weight act only
from the synapse's next spike on. `correct_current=True` adds to this model what wavewarp does
(a per-synapse trace of i_j, and `S_post += dw * i_j` wherever w changes), so that the two can
be compared exactly. The bench times the model without it: where one process runs both
(`brian2_waves`, the bench's C++ waves), the correction is a switch, each cell's constant
`corrected`, so that one build serves both runs; the C++ binary is compiled once per sheet and
run with the switch off (the model as Brian2 runs it: every added term is multiplied by 0, so
every spike, weight and current is as without the correction's code) and then on, through
Brian2's `device.run(run_args=...)`.

Each run is its own process (Brian2's device is global state, and importing Brian2 into the
bench's process would leave it a large heap for the garbage collector to walk during the timed
waves). That process imports numpy and Brian2 only, so it may be another interpreter than the
caller's (`tests/test_brian2_agreement.py` builds one where this environment lacks Brian2).
A failed build or run raises.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

TARGETS = ("cpp_standalone", "cython", "numpy")


def brian2_available() -> bool:
    """Without importing it here (see the module's docstring)."""
    import importlib.util

    return importlib.util.find_spec("brian2") is not None


def model_constants(params) -> dict:
    """The numbers Brian2's model takes, from wavewarp's `ModelParameters` as the wave runs them
    (the wave's synaptic gain and adaptation scale applied): plain floats, ms, mV, nA, MOhm."""
    from wavewarp.model.kernel_params import active_steps, refractory_steps

    n, s, st, w = params.neuron, params.synapse, params.stdp, params.wave
    return {
        "dt": n.dt, "u_rest": n.u_rest, "u_reset": n.u_reset, "threshold": n.threshold, "resistance": n.resistance,
        "tau_m": n.tau_m, "refractory_steps": refractory_steps(params), "tau_ca": n.tau_ca,
        "ca_increment": n.ca_increment * w.adaptation_scale, "tau_syn": s.tau_syn, "a_syn": s.a_syn * w.synaptic_gain,
        "b_syn": s.b_syn, "supralinear": s.summation == "supralinear",
        "active_steps": active_steps(params), "tau_stdp": st.tau,
        "amplitude_causal": st.amplitude_causal, "amplitude_anticausal": st.amplitude_anticausal,
        "w_min": st.w_min, "polarity": -1.0,
    }


def wave_inputs(pre: np.ndarray, weights: np.ndarray, exciter_current: np.ndarray, exciter_on: np.ndarray,
                exciter_off: np.ndarray, steps: int) -> dict:
    """What Brian2 is given: pre [N, m] (-1: an empty slot), the weights before the wave [N, m] nA,
    each cell's exciter current (nA), first step on and first step off again (steps after the
    wave's start), and the steps to run."""
    return {"pre": np.asarray(pre, np.int64), "weight": np.asarray(weights, np.float64),
            "exciter_current": np.asarray(exciter_current, np.float64),
            "exciter_on": np.asarray(exciter_on, np.int64), "exciter_off": np.asarray(exciter_off, np.int64),
            "steps": int(steps)}


def brian2_wave(result, pre: np.ndarray, weights_before: np.ndarray, params, target: str = "numpy", *,
                correct_current: bool = False, repeats: int = 1, python: str | None = None) -> tuple:
    """Brian2 on the sheet of wavewarp's wave `result` (a `WaveResult`: its exciters and steps),
    with synapses `pre` at `weights_before` and wavewarp's `params`: (its
    `wave_agreement.WaveRecord`, `run_brian2`'s output)."""
    return brian2_waves(result, pre, weights_before, params, target, runs=[(correct_current, repeats)],
                        python=python)[0]


def brian2_waves(result, pre: np.ndarray, weights_before: np.ndarray, params, target: str = "numpy", *,
                 runs=((False, 1), (True, 1)), python: str | None = None) -> list[tuple]:
    """`brian2_wave` for each (correct_current, repeats) of `runs`, in one process on one network
    (C++: one build, each run the built binary with its switch, see the module's docstring)."""
    from wavewarp.phases.wave_agreement import exciter_arrays, spike_record

    n, dt = len(pre), params.neuron.dt
    amp, on, off = exciter_arrays(result, n, params.wave.exciter_current, dt)
    outs = run_brian2(wave_inputs(pre, weights_before, amp, on, off, result.steps), model_constants(params), target,
                      runs=runs, python=python)
    return [(spike_record(out["spike_cell"], out["spike_step"], n, weights_before, out["weight_after"], out["ca"],
                          out["u"], out["syn_sum"]), out) for out in outs]


def run_brian2(inputs: dict, constants: dict, target: str = "numpy", *, correct_current: bool = False,
               repeats: int = 1, python: str | None = None, runs=None):
    """One wave in Brian2 with `target` in TARGETS, in its own process (`python`: the interpreter,
    default this one). Returns spike_cell and spike_step (every spike, steps after the wave's
    start), weight_after [N, m] (nA, NaN in empty slots), and at the end ca [N] (i_Ca, nA), u [N]
    (mV), syn_sum [N] (S, the sum_j w_j i_j each cell integrates next, nA) and inputs_active [N];
    run_s (the best of `repeats`; the C++ binary's own timing) and compile_s (C++ only, else None).
    With `runs`, a list of (correct_current, repeats): a list of those, one a run, from one
    process and one network (one C++ build)."""
    if target not in TARGETS:
        raise ValueError(f"unknown Brian2 target {target!r}; expected one of {TARGETS}")
    single = runs is None
    runs = [(bool(correct_current), int(repeats))] if single else [(bool(c), int(r)) for c, r in runs]
    with tempfile.TemporaryDirectory() as tmp:
        np.savez(Path(tmp) / "inputs.npz", **inputs)
        job = {"constants": constants, "target": target, "runs": runs}
        (Path(tmp) / "job.json").write_text(json.dumps(job))
        proc = subprocess.run([python or sys.executable, str(Path(__file__).resolve()), tmp],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"Brian2 {target} failed:\n{proc.stderr[-3000:]}")
        results = []
        for k in range(len(runs)):
            with np.load(Path(tmp) / f"result{k}.npz") as out:
                results.append({key: out[key] for key in out.files})
    for result in results:
        for key in ("run_s", "compile_s"):
            v = float(result[key])
            result[key] = None if math.isnan(v) else v
    return results[0] if single else results


def _build(b2, inputs: dict, c: dict, correct_current: bool | str):
    """The network of the module's docstring on `inputs`, with the constants `c`; correct_current
    "switch": with the correction's terms times each cell's `corrected` (0 unless set)."""
    switch = correct_current == "switch"
    pre = inputs["pre"]
    n, m = pre.shape
    dt = c["dt"] * b2.ms
    ns = dict(u_rest=c["u_rest"] * b2.mV, R=c["resistance"] * b2.Mohm, tau_m=c["tau_m"] * b2.ms,
              tau_ca=c["tau_ca"] * b2.ms, tau_syn=c["tau_syn"] * b2.ms, a_syn=c["a_syn"], b_syn=c["b_syn"],
              ca_inc=c["ca_increment"] * b2.nA, tau_stdp=c["tau_stdp"] * b2.ms,
              A_ij=c["amplitude_anticausal"] * b2.nA, A_ji=c["amplitude_causal"] * b2.nA,
              w_min=c["w_min"] * b2.nA, w_max=1.0 * b2.amp, d=c["polarity"], active_steps=c["active_steps"])
    gain = "a_syn * tanh(b_syn * inputs_active)" if c["supralinear"] else "a_syn"  # Eq. 3, or a linear sum
    eqs = f"""
    du/dt = (u_rest - u + R * (i_syn + i_ext - ca)) / tau_m : volt (unless refractory)  # Eq. 1
    dca/dt = -ca / tau_ca : amp  # Eq. 2
    dS/dt = -S / tau_syn : amp  # sum_j w_j i_j of Eq. 3
    i_syn = {gain} * S : amp  # Eq. 3
    i_ext = exc * int(t_in_timesteps >= exc_on) * int(t_in_timesteps < exc_off) : amp
    inputs_active : 1  # sum_j H(i_j) of Eq. 3
    exc : amp
    exc_on : integer (constant)
    exc_off : integer (constant)
    {"corrected : 1 (constant)" if switch else ""}
    """
    g = b2.NeuronGroup(n, eqs, threshold="u >= %r*mV" % c["threshold"],
                       reset="u = %r*mV; ca += ca_inc" % c["u_reset"],
                       refractory=(c["refractory_steps"] + 1) * dt, method="exponential_euler", namespace=ns)
    g.u = c["u_rest"] * b2.mV
    g.exc = inputs["exciter_current"] * b2.nA
    g.exc_on = inputs["exciter_on"]
    g.exc_off = inputs["exciter_off"]
    trace = "dy/dt = -y / tau_syn : 1 (event-driven)" if correct_current else ""
    # the current already flowing changes with w (wavewarp), or not (Brian2's way), or as the
    # target cell's switch says
    factor = "corrected_post * " if switch else ""
    on_pre_delivery = f"S_post += w_old + {factor}(w - w_old) * y" if correct_current else "S_post += w_old"
    on_post_delivery = f"S_post += {factor}(w - w_old) * y" if correct_current else ""
    s = b2.Synapses(g, g, model=f"""
        w : amp
        slot : integer (constant)
        tprev : integer
        dapre/dt = -apre / tau_stdp : 1 (event-driven)
        dapost/dt = -apost / tau_stdp : 1 (event-driven)
        {trace}
        """, on_pre={
        "pre": f"""
            inputs_active_post += int(t_in_timesteps - tprev > active_steps)
            tprev = t_in_timesteps
            {"y += 1" if correct_current else ""}
            w_old = w
            w = clip(w - d * A_ij * apost, w_min, w_max)
            {on_pre_delivery}
            apre += 1
            """,
        "expire": "inputs_active_post -= int(timestep(lastspike_pre, dt) == t_in_timesteps - active_steps)",
    }, on_post=f"""
        w_old = w
        w = clip(w + d * A_ji * apre, w_min, w_max)
        {on_post_delivery}
        apost += 1
        """, delay={"expire": c["active_steps"] * dt}, namespace=ns)
    post = np.repeat(np.arange(n), m)
    src = pre.reshape(-1)
    ok = src >= 0
    s.connect(i=src[ok], j=post[ok])
    s.slot = np.flatnonzero(ok)
    s.w = inputs["weight"].reshape(-1)[ok] * b2.nA
    s.tprev = -(1 << 30)  # never fired (integer variables are int32)
    mon = b2.SpikeMonitor(g)
    return b2.Network(g, s, mon), g, s, mon


def _simulate(folder: str) -> None:
    """The subprocess: reads inputs.npz and job.json in `folder`, writes result{k}.npz there, one
    for each of the job's runs."""
    import brian2 as b2

    job = json.loads((Path(folder) / "job.json").read_text())
    c, target, runs = job["constants"], job["target"], job["runs"]
    with np.load(Path(folder) / "inputs.npz") as f:
        inputs = {k: f[k] for k in f.files}
    steps = int(inputs["steps"])
    flags = {bool(corrected) for corrected, _ in runs}
    model = "switch" if len(flags) > 1 else flags.pop()
    b2.prefs.codegen.target = "cython" if target == "cython" else "numpy"
    standalone = Path(folder) / "standalone"
    if target == "cpp_standalone":
        b2.set_device("cpp_standalone", build_on_run=False, directory=str(standalone))
        b2.prefs.devices.cpp_standalone.openmp_threads = 0
    b2.defaultclock.dt = c["dt"] * b2.ms
    net, g, s, mon = _build(b2, inputs, c, model)
    duration = steps * b2.defaultclock.dt
    compile_s = math.nan
    if target == "cpp_standalone":
        net.run(duration, namespace={})
        t0 = time.perf_counter()
        b2.device.build(directory=str(standalone), compile=True, run=False)
        compile_s = time.perf_counter() - t0
    else:
        net.store()
        net.run(b2.defaultclock.dt, namespace={})  # compiles the code objects
    for k, (corrected, repeats) in enumerate(runs):
        times = []
        for _ in range(int(repeats)):
            if target == "cpp_standalone":
                run_args = {g.corrected: float(corrected)} if model == "switch" else None
                b2.device.run(directory=str(standalone), run_args=run_args)
                times.append(float(b2.device._last_run_time))  # the binary's own timing of the run
            else:
                net.restore()
                if model == "switch":
                    g.corrected = float(corrected)
                t0 = time.perf_counter()
                net.run(duration, namespace={})
                times.append(time.perf_counter() - t0)
                if int(round(float(net.t / b2.defaultclock.dt))) != steps:
                    raise RuntimeError(f"Brian2 ran {net.t} rather than {steps} steps")
        n, m = inputs["pre"].shape
        weight_after = np.full(n * m, np.nan)
        weight_after[np.asarray(s.slot[:])] = np.asarray(s.w[:]) / float(b2.nA)
        np.savez(Path(folder) / f"result{k}.npz",
                 spike_cell=np.asarray(mon.i[:], np.int64),
                 spike_step=np.round(np.asarray(mon.t[:]) / float(b2.defaultclock.dt)).astype(np.int64),
                 weight_after=weight_after.reshape(n, m), ca=np.asarray(g.ca[:]) / float(b2.nA),
                 u=np.asarray(g.u[:]) / float(b2.mV), inputs_active=np.asarray(g.inputs_active[:]),
                 syn_sum=np.asarray(g.S[:]) / float(b2.nA), run_s=min(times), compile_s=compile_s)


if __name__ == "__main__":
    _simulate(sys.argv[1])
