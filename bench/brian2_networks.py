#!/usr/bin/env python3
"""brain-core's mushroom-body (MB) and Behavior Selection Network (BSN) in Brian2, timed.

The same networks as `brain-core/examples/network_bench.rs` (see bench/README.md):

- mb: `MbConfig::default()` -- 6 Izhikevich class-I neurons (Odor1, Odor2, Punishment,
  Reward, Escape, Approach), fixed synapses +10 / -3, plastic Odor -> Escape/Approach
  synapses under pair STDP from 0.05 with the reinforcement LTP gate and the 1 % decay
  every 100 network steps; R robot steps (default 100) of 100 network steps under the
  Table I encounter schedule A, B, C, D (odor 0.8; odor + effect 0.85; three steps away).
- bsn: `BsnConfig::paper()` -- 4 input neurons (drive * 40 + noise sigma = 2) and 4 WTA
  neurons with the paper's W and Y; drives 1.0, 0.8, 0.8, 0.8; 10,000 network steps.

One network step is one Brian2 time step: the equations are written in Izhikevich's time
unit (`tu` = 1 ms here), so dt = h * tu = 0.5 ms, and forward Euler (`method='euler'`)
takes exactly brain-core's step. Every other update of brain-core is a discrete map per
network step; it is written as that map (a `run_regularly` operation, or a synaptic
pathway) in the slot that gives brain-core's order of operations within a step:

    groups          summed synaptic currents from the previous step's s (Brian2 runs
                    summed-variable updaters before the state updater), then Euler v, u
    before_thresholds   v = max(v, v_min)
    thresholds      v >= v_peak
    resets          v = c; u += d; sp = 1          (resets moved before synapses, below)
    after_resets    x = x (1 - 1/tau_s) + sp; s += (e x - s)/tau_s; traces decay
    before_synapses the LTP gate of Escape / Approach from the new s of Punishment / Reward
    synapses        STDP: on_post w += gate A+ p_pre (first), on_pre w -= A- q_post
    after_synapses  clip w to [0, w_max]; every 100th step w *= 0.99
    end             p += sp; q += sp; sp = 0

Differences from brain-core (also in bench/README.md):
- Brian2 computes in double precision only; brain-core's `Fixed` (16.16) has no Brian2
  counterpart. Brian2 is compared with both of brain-core's arithmetics.
- The BSN noise: Brian2's `randn()` (a Gaussian from Brian2's own generator, drawn for all
  8 neurons, sigma = 0 on the WTA ones) instead of brain-core's Irwin-Hall(4) deviates from
  xoshiro128++ (drawn for the 4 input neurons). The spike counts agree in distribution, not
  spike for spike. `--noise-file` feeds Brian2 brain-core's own samples (from
  `network_bench --dump-bsn-noise`) through a TimedArray, for the check.
- Sums and products are evaluated in another order (sympy renders the Euler step as
  `dt/tu * (k0 + (((I_ext + I_noise) + I_syn) + k1 v) + k2 v^2 - u) + v`, brain-core as
  `v + h ((((k2 v v + k1 v) + k0) - u) + I)`; standalone compiles with Brian2's default
  `-O3 -ffast-math -march=native`). In f64 that is rounding only: the MB's spike trains are
  identical, the BSN's (same noise) identical for about 2,500 steps, after which a
  rounding-level difference moves one spike by one step and the noisy trajectories part.
- The STDP traces are per neuron (as in brain-core), not Brian2's usual per-synapse
  event-driven traces, so that simultaneous pre and post spikes change nothing (brain-core's
  rule); the gate is a summed variable over one synapse, moved to after the s update; the
  decay counts time steps (`t_in_timesteps`) instead of keeping a counter.
- The MB's read-out (reaction per robot step) is not computed; the BSN's winner is computed
  after the run from the recorded spikes (SpikeMonitor), not online.

Prints one JSON object per line, with the fields of network_bench's lines plus the Brian2
timings, all of one run of all the steps, medians over `--repeats` runs:
- `seconds`: the process's CPU time of the simulation alone. Standalone: Brian2's own
  timer (std::clock() around the C++ run loop, in last_run_info.txt) of each re-run of the
  compiled binary. Runtime: `time.process_time()` around `Network.run` of a restored
  network with warm code caches (includes Brian2's per-run preparation in Python).
- `wall_seconds`: the same runs by a monotonic wall clock (standalone: code inserted
  around the `Network::run` call of main()).
- `build_run_seconds`: the first run including code generation and compilation from an
  empty cache; `process_seconds` (standalone): the wall time of one run of the binary
  (process start, loading, the run, writing the results).
"""

import argparse
import json
import os
import re
import shutil
import statistics
import sys
import tempfile
import time

import numpy as np

# brain-core's defaults (brain-core/src/{neuron,synapse,stdp,mb,bsn}.rs).
NEURON = dict(a=0.02, b=-0.1, c=-55.0, d=6.0, k2=0.04, k1=5.0, k0=140.0,
              v_peak=30.0, v_min=-90.0, v0=-70.0, h=0.5)  # NeuronConfig::CLASS_1
TAU_S = 40.0  # SynapseConfig: steps
STDP = dict(a_plus=0.8, a_minus=0.2, tau_plus=20.0, tau_minus=20.0, w_max=20.0,
            w_init=0.05, decay=0.01, decay_period=100)  # StdpConfig::default()
MB = dict(g_in=50.0, w_exc=10.0, w_inh=-3.0, steps_per_robot_step=100,
          ltp_threshold=0.1)  # MbConfig::default()
BSN_W = np.array([[10.0, 1.5, 0.0, 0.0],
                  [1.5, 10.0, 0.0, 0.0],
                  [1.5, 1.5, 10.0, 0.0],
                  [0.0, 0.0, 1.5, 10.0]])  # BsnConfig::paper(): w[i][j], drive i -> behavior j
BSN_Y = np.where(np.eye(4, dtype=bool), 3.0, -3.0)  # y[k][j], WTA k -> WTA j
BSN = dict(g_drive=40.0, sigma=2.0, window=100, switch_margin=0, steps=10_000)
BSN_DRIVES = [1.0, 0.8, 0.8, 0.8]

# The MB input schedule of network_bench.rs.
ODOR, EFFECT, ENCOUNTER = 0.8, 0.85, 5
MB_NEURONS = ["odor1", "odor2", "punishment", "reward", "escape", "approach"]
BSN_NEURONS = ["input1", "input2", "input3", "input4", "wta1", "wta2", "wta3", "wta4"]


def mb_levels(k):
    """Sensor levels [odor1, odor2, punishment, reward] of robot step k (as network_bench)."""
    objects = [(0, 2), (1, 3), (1, 2), (1, None)]  # A, B, C, D: (odor, effect neuron)
    odor, effect = objects[(k // ENCOUNTER) % len(objects)]
    levels = [0.0] * 4
    phase = k % ENCOUNTER
    if phase in (0, 1):
        levels[odor] = ODOR
    if phase == 1 and effect is not None:
        levels[effect] = EFFECT
    return levels


def neuron_equations(current):
    """Izhikevich class I in Izhikevich's time unit `tu`; `current` is the input's name(s)."""
    return f"""
    dv/dt = (k2*v**2 + k1*v + k0 - u + {current})/tu : 1
    du/dt = a*(b*v - u)/tu : 1
    x : 1   # alpha synapse of this neuron's output: rise
    s : 1   # alpha synapse: activation, the factor of every weight from this neuron
    sp : 1  # 1 in the step the neuron spiked
    """


def namespace(b2):
    n = NEURON
    return dict(
        tu=b2.ms, a=n["a"], b=n["b"], c=n["c"], d=n["d"], k2=n["k2"], k1=n["k1"],
        k0=n["k0"], v_peak=n["v_peak"], v_min=n["v_min"],
        x_decay=1.0 - 1.0 / TAU_S, inv_tau=1.0 / TAU_S,
        p_decay=np.exp(-1.0 / STDP["tau_plus"]), q_decay=np.exp(-1.0 / STDP["tau_minus"]),
        A_plus=STDP["a_plus"], A_minus=STDP["a_minus"], w_max=STDP["w_max"],
        decay=STDP["decay"], decay_period=STDP["decay_period"],
        g_in=MB["g_in"], theta=MB["ltp_threshold"],
    )


# Brian2's summed variables, Euler state update, threshold and reset, as the per-step
# discrete map of brain-core (module docstring). Resets move before the synapses so that the
# STDP pathways see the traces and the gate after this step's synapse update, as in
# brain-core; the spike flag `sp` carries "spiked this step" to the later slots.
SCHEDULE = ["start", "groups", "thresholds", "resets", "synapses", "end"]
CLAMP = "v = clip(v, v_min, inf)"
ALPHA = "x = x*x_decay + sp\ns = s + inv_tau*(e*x - s)"


def build_mb(b2, robot_steps, record=False):
    """The MB network: (objects, namespace, spike monitor, plastic synapses, duration)."""
    steps_per = MB["steps_per_robot_step"]
    levels = np.zeros((robot_steps, 6))
    for k in range(robot_steps):
        levels[k, :4] = mb_levels(k)
    # Sensor levels held for a robot step (100 network steps); clipped to [0, 1] as in
    # MushroomBody::robot_step.
    ns = namespace(b2)
    ns["mb_levels"] = b2.TimedArray(np.clip(levels, 0.0, 1.0),
                                    dt=steps_per * NEURON["h"] * b2.ms)
    eqs = neuron_equations("g_in*mb_levels(t, i) + I_fix + I_pl") + """
    I_fix : 1   # from the fixed synapses
    I_pl : 1    # from the plastic synapses
    p : 1       # STDP pre trace
    q : 1       # STDP post trace
    gate : 1    # LTP gate (Escape: Punishment's s > theta; Approach: Reward's)
    """
    g = b2.NeuronGroup(6, eqs, threshold="v >= v_peak", reset="v = c\nu = u + d\nsp = 1",
                       method="euler", name="mb_neurons")
    g.v = NEURON["v0"]
    g.u = NEURON["b"] * NEURON["v0"]
    g.run_regularly(CLAMP, when="before_thresholds", name="mb_clamp")
    g.run_regularly(ALPHA + "\np = p*p_decay\nq = q*q_decay", when="after_resets",
                    name="mb_alpha")
    g.run_regularly("p = p + sp\nq = q + sp\nsp = 0", when="end", name="mb_traces")

    odor1, odor2, pun, rew, esc, app = range(6)
    fixed = b2.Synapses(g, g, "w : 1\nI_fix_post = w*s_pre : 1 (summed)", name="mb_fixed")
    pairs = [(pun, esc, MB["w_exc"]), (rew, app, MB["w_exc"]), (pun, app, MB["w_inh"]),
             (rew, esc, MB["w_inh"]), (esc, app, MB["w_inh"]), (app, esc, MB["w_inh"])]
    fixed.connect(i=[p[0] for p in pairs], j=[p[1] for p in pairs])
    fixed.w = [p[2] for p in pairs]

    # The reinforcement gate reads another neuron's s: a summed variable over one synapse,
    # moved from its default slot (before the state update) to after this step's s update.
    gate = b2.Synapses(g, g, "gate_post = int(s_pre > theta) : 1 (summed)", name="mb_gate")
    gate.connect(i=[pun, rew], j=[esc, app])
    gate.summed_updaters["gate_post"].when = "before_synapses"

    plastic = b2.Synapses(
        g, g, "w : 1\nI_pl_post = w*s_pre : 1 (summed)",
        on_pre="w = w - A_minus*q_post", on_post="w = w + gate_post*A_plus*p_pre",
        name="mb_plastic")
    plastic.connect(i=[odor1, odor1, odor2, odor2], j=[esc, app, esc, app])
    plastic.w = STDP["w_init"]
    plastic.pre.order = 2  # after on_post: brain-core adds A+ p, then subtracts A- q
    # Clip, then every decay_period-th network step (counted from 1) the 1 % decay.
    plastic.run_regularly(
        "w = clip(clip(w, 0, w_max)*(1 - decay*int((t_in_timesteps + 1) % decay_period == 0)),"
        " 0, w_max)", when="after_synapses", name="mb_clip_decay")
    mon = b2.SpikeMonitor(g, record=record, name="mb_spikes")
    duration = robot_steps * steps_per * NEURON["h"] * b2.ms
    return [g, fixed, gate, plastic, mon], ns, mon, plastic, duration


def build_bsn(b2, noise_file=None):
    """The BSN network: (objects, namespace, spike monitor, duration)."""
    steps = BSN["steps"]
    ns = namespace(b2)
    eqs = neuron_equations("I_ext + I_noise + I_syn") + """
    I_ext : 1 (constant)   # g_drive * drive (inputs); the evaluation bias, 0 here (WTA)
    sigma : 1 (constant)   # noise amplitude: 2 on the inputs, 0 on the WTA neurons
    I_syn : 1
    """
    if noise_file is None:
        eqs += "I_noise = sigma*randn() : 1 (constant over dt)\n"
    else:
        raw = np.fromfile(noise_file, dtype="<f8")
        if raw.size != steps * 4:
            sys.exit(f"{noise_file}: {raw.size} samples, expected {steps * 4}")
        samples = np.zeros((steps, 8))
        samples[:, :4] = raw.reshape(steps, 4)
        ns["bsn_noise"] = b2.TimedArray(samples, dt=NEURON["h"] * b2.ms)
        eqs += "I_noise = bsn_noise(t, i) : 1\n"
    g = b2.NeuronGroup(8, eqs, threshold="v >= v_peak", reset="v = c\nu = u + d\nsp = 1",
                       method="euler", name="bsn_neurons")
    g.v = NEURON["v0"]
    g.u = NEURON["b"] * NEURON["v0"]
    g.I_ext = [BSN["g_drive"] * np.clip(d, 0, 1) for d in BSN_DRIVES] + [0.0] * 4
    g.sigma = [BSN["sigma"]] * 4 + [0.0] * 4
    g.run_regularly(CLAMP, when="before_thresholds", name="bsn_clamp")
    g.run_regularly(ALPHA + "\nsp = 0", when="after_resets", name="bsn_alpha")
    syn = b2.Synapses(g, g, "w : 1\nI_syn_post = w*s_pre : 1 (summed)", name="bsn_syn")
    pre, post, w = [], [], []
    for i in range(4):
        for j in range(4):
            pre.append(i), post.append(4 + j), w.append(BSN_W[i, j])
    for k in range(4):
        for j in range(4):
            pre.append(4 + k), post.append(4 + j), w.append(BSN_Y[k, j])
    syn.connect(i=pre, j=post)
    syn.w = w
    mon = b2.SpikeMonitor(g, name="bsn_spikes")
    return [g, syn, mon], ns, mon, steps * NEURON["h"] * b2.ms


# Written after Network::run in the standalone main(): the wall time of the run, in the
# project directory (the binary's working directory).
WALL_CLOCK_END = """{
    struct timespec _wall1; clock_gettime(CLOCK_MONOTONIC, &_wall1);
    FILE *_f = fopen("wall_run_seconds.txt", "w");
    fprintf(_f, "%.9f", (_wall1.tv_sec - _wall0.tv_sec) + 1e-9 * (_wall1.tv_nsec - _wall0.tv_nsec));
    fclose(_f);
}"""


def median(xs):
    return statistics.median(xs) if xs else None


def remove_step_clock(path):
    """Moves the CPU-clock read of Brian2's standalone run loop (Network::run, once per time
    step, for its progress report and maximum_run_time, neither used here) to after the loop.
    The loop's work is otherwise unchanged, and Brian2's run-time measurement still covers
    the whole loop."""
    with open(path) as f:
        src = f.read()
    pattern = re.compile(
        r"(        clock = next_clocks\(\);\n)"
        r"(\s*current = std::clock\(\);\n\s*elapsed_realtime = [^;]*;\n)")
    match = pattern.search(src)
    if match is None or "_last_run_time = elapsed_realtime;" not in src:
        sys.exit(f"{path}: Brian2's run loop is not the one this script knows how to patch")
    src = src[:match.start(2)] + src[match.end(2):]
    src = src.replace("    _last_run_time = elapsed_realtime;",
                      match.group(2) + "    _last_run_time = elapsed_realtime;", 1)
    with open(path, "w") as f:
        f.write(src)


def spike_steps(b2, mon):
    """The network step (from 0) of each recorded spike."""
    return np.round(np.asarray(mon.t_) / float(NEURON["h"] * b2.ms)).astype(int)


def bsn_winner(spike_i, spike_t_steps):
    """The BSN read-out of brain-core's Bsn::close_window over the recorded spikes."""
    window, margin = BSN["window"], BSN["switch_margin"]
    counts = np.zeros((BSN["steps"] // window, 4), dtype=int)
    for i, k in zip(spike_i, spike_t_steps):
        if i >= 4:
            counts[k // window, i - 4] += 1
    winner = None
    for row in counts:
        best = row.max()
        leaders = np.flatnonzero(row == best)
        if best > 0 and len(leaders) == 1:
            holder = 0 if winner is None else row[winner]
            if winner is None or best > holder + margin:
                winner = int(leaders[0])
    return None if winner is None else winner + 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mode", choices=["runtime", "cpp_standalone"], required=True)
    ap.add_argument("--network", choices=["mb", "bsn"], required=True)
    ap.add_argument("--mb-robot-steps", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=None,
                    help="timed runs after the first (default: 20 standalone, 3 runtime; 0: the "
                         "first run only, untimed)")
    ap.add_argument("--runtime-target", choices=["cython", "numpy"], default="cython",
                    help="code generation target of runtime mode (numpy if cython is missing)")
    ap.add_argument("--build-dir", default=None,
                    help="standalone project / cython cache directory (default: a temp dir)")
    ap.add_argument("--no-step-clock", action="store_true",
                    help="standalone: remove the per-step std::clock() call from Brian2's "
                         "generated run loop (a diagnostic, not a Brian2 mode)")
    ap.add_argument("--dump-spikes", default=None, metavar="PATH",
                    help="write the spike train, one 'step neuron' line per spike")
    ap.add_argument("--noise-file", default=None,
                    help="BSN: brain-core's noise samples instead of randn() (a check)")
    args = ap.parse_args()

    import brian2 as b2

    b2.BrianLogger.log_level_warn()
    repeats = args.repeats if args.repeats is not None else (
        20 if args.mode == "cpp_standalone" else 3)
    work_dir = args.build_dir or tempfile.mkdtemp(prefix=f"brian2-{args.network}-")
    # An empty build directory: build_run_seconds includes all code generation and
    # compilation.
    shutil.rmtree(work_dir, ignore_errors=True)
    os.makedirs(work_dir)

    target = args.mode
    if args.mode == "cpp_standalone":
        b2.set_device("cpp_standalone", directory=work_dir, build_on_run=False)
    else:
        target = args.runtime_target
        if target == "cython":
            try:
                import Cython  # noqa: F401
            except ImportError:
                target = "numpy"
        b2.prefs.codegen.target = target
        b2.prefs.codegen.runtime.cython.cache_dir = os.path.join(work_dir, "cython")

    b2.defaultclock.dt = NEURON["h"] * b2.ms
    b2.seed(args.seed)
    if args.network == "mb":
        objects, ns, mon, plastic, duration = build_mb(b2, args.mb_robot_steps,
                                                       record=bool(args.dump_spikes))
        names = MB_NEURONS
    else:
        objects, ns, mon, duration = build_bsn(b2, args.noise_file)
        names = BSN_NEURONS
    net = b2.Network(*objects)
    net.schedule = SCHEDULE
    steps = int(round(duration / (NEURON["h"] * b2.ms)))

    cpu, wall, process = [], [], []
    if args.mode == "cpp_standalone":
        # Brian2's own timer (last_run_info.txt) is std::clock(), the process's CPU time,
        # around its run loop. A monotonic wall clock around the same Network::run call:
        b2.device.insert_code(
            "before_network_run",
            "struct timespec _wall0; clock_gettime(CLOCK_MONOTONIC, &_wall0);")
        b2.device.insert_code("after_network_run", WALL_CLOCK_END)
        net.run(duration, namespace=ns)
        t0 = time.perf_counter()
        if args.no_step_clock:
            b2.device.build(directory=work_dir, compile=False, run=False)
            remove_step_clock(os.path.join(work_dir, "network.cpp"))
            b2.device.compile_source(work_dir, "gcc", False, False)
            b2.device.run(directory=work_dir, with_output=False)
        else:
            b2.device.build(directory=work_dir, compile=True, run=True, with_output=False)
        build_run = time.perf_counter() - t0
        for _ in range(repeats):
            b2.device.run(directory=work_dir, with_output=False)
            cpu.append(b2.device._last_run_time)
            with open(os.path.join(work_dir, "wall_run_seconds.txt")) as f:
                wall.append(float(f.read()))
            process.append(b2.device.timers["run_binary"])
    else:
        net.store("initial")
        t0 = time.perf_counter()
        net.run(duration, namespace=ns)
        build_run = time.perf_counter() - t0
        for _ in range(repeats):
            net.restore("initial")
            b2.seed(args.seed)
            c0, t0 = time.process_time(), time.perf_counter()
            net.run(duration, namespace=ns)
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)

    counts = [int(c) for c in np.asarray(mon.count)]
    line = dict(
        tool="brian2", mode=args.mode, network=args.network, network_steps=steps,
        seconds=median(cpu), seconds_clock="process_cpu",
        wall_seconds=median(wall), wall_seconds_min=min(wall, default=None), repeats=len(cpu),
        steps_per_s=steps / median(cpu) if cpu else None,
        spikes=sum(counts), spikes_by_neuron=dict(zip(names, counts)),
        build_run_seconds=build_run, codegen_target=target,
        brian2_version=b2.__version__,
    )
    if args.mode == "cpp_standalone":
        line["step_clock"] = not args.no_step_clock
    if process:
        line["process_seconds"] = median(process)
    if args.network == "mb":
        w = np.asarray(plastic.w)
        line["weights"] = dict(odor1_escape=w[0], odor1_approach=w[1],
                               odor2_escape=w[2], odor2_approach=w[3])
    else:
        line["winner"] = bsn_winner(np.asarray(mon.i), spike_steps(b2, mon))
        line["noise"] = "flybrain" if args.noise_file else "randn"
    if args.dump_spikes:
        with open(args.dump_spikes, "w") as f:
            for k, i in sorted(zip(spike_steps(b2, mon), np.asarray(mon.i))):
                f.write(f"{k} {i}\n")
    print(json.dumps(line, default=float), flush=True)
    if not args.build_dir:
        shutil.rmtree(work_dir, ignore_errors=True)


if __name__ == "__main__":
    main()
