#!/usr/bin/env python3
"""flybrain against Brian2 on the same machine, in one run: the MB and the BSN network.

    python3 bench/compare.py [--out runs/bench/brian2.json] [--mb-robot-steps 100]

Builds and runs `brain-core/examples/network_bench.rs` (f64 and Fixed), runs
`bench/brian2_networks.py` for each network in Brian2's runtime mode (Cython and numpy code
generation) and C++ standalone mode (as shipped, and with the per-step clock read of its run
loop removed, a diagnostic), checks that both tools did the same work (spike counts), prints
one table and the speed-ups, and writes everything with a description of the machine to
`--out`. See bench/README.md.
"""

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

# (label, arguments of brian2_networks.py)
BRIAN2_MODES = {
    "runtime-cython": ["--mode", "runtime", "--runtime-target", "cython"],
    "runtime-numpy": ["--mode", "runtime", "--runtime-target", "numpy"],
    "standalone": ["--mode", "cpp_standalone"],
    "standalone-noclock": ["--mode", "cpp_standalone", "--no-step-clock"],
}

CLOCK_PROBE = r"""
#include <chrono>
#include <cstdio>
#include <ctime>
int main() {
    const int n = 200000;
    volatile std::clock_t sink = 0;
    std::clock_t c0 = std::clock();
    auto w0 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; i++) sink = std::clock();
    auto w1 = std::chrono::steady_clock::now();
    std::clock_t c1 = std::clock();
    std::printf("%.1f %.1f\n", 1e9 * (c1 - c0) / CLOCKS_PER_SEC / n,
                std::chrono::duration<double, std::nano>(w1 - w0).count() / n);
}
"""


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def json_lines(text):
    return [json.loads(line) for line in text.splitlines() if line.startswith("{")]


def run(cmd, **kw):
    log("$ " + " ".join(cmd))
    return subprocess.run(cmd, check=True, text=True, stdout=subprocess.PIPE, **kw).stdout


def version_of(cmd):
    try:
        return subprocess.run(cmd, text=True, capture_output=True).stdout.strip().splitlines()[0]
    except (OSError, IndexError):
        return None


def clock_probe():
    """CPU and wall nanoseconds of one std::clock() call (Brian2's run loop makes one per step)."""
    with tempfile.TemporaryDirectory() as d:
        src, exe = os.path.join(d, "probe.cpp"), os.path.join(d, "probe")
        with open(src, "w") as f:
            f.write(CLOCK_PROBE)
        try:
            subprocess.run(["g++", "-O2", src, "-o", exe], check=True, capture_output=True)
            cpu, wall = map(float, subprocess.run([exe], check=True, text=True,
                                                  capture_output=True).stdout.split())
        except (OSError, subprocess.CalledProcessError):
            return None
    return {"cpu_ns": cpu, "wall_ns": wall}


def machine():
    model = None
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    info = {
        "cpu_model": model or platform.processor(),
        "cores": os.cpu_count(),
        "os": platform.platform(),
        "python": platform.python_version(),
        "rustc": version_of(["rustc", "--version"]),
        "gxx": version_of(["g++", "--version"]),
        "loadavg_at_start": None,
    }
    try:
        with open("/proc/loadavg") as f:
            info["loadavg_at_start"] = " ".join(f.read().split()[:3])
    except OSError:
        pass
    for mod in ["brian2", "numpy", "Cython"]:
        try:
            info[mod.lower()] = __import__(mod).__version__
        except ImportError:
            info[mod.lower()] = None
    return info


def fmt(x, digits=4):
    if x is None:
        return "-"
    if x >= 100:
        return f"{x:.0f}"
    return f"{x:.{digits}g}"


def label(r):
    if r["tool"] == "flybrain":
        return f"flybrain {r['mode']}"
    if r["mode"] == "runtime":
        return f"Brian2 runtime ({r['codegen_target']})"
    return "Brian2 standalone" + ("" if r.get("step_clock", True) else " (no step clock)")


def table(results, speedups):
    cols = ["tool / mode", "network", "steps", "CPU s", "wall s", "steps/s", "spikes",
            "build+run s"]
    rows = []
    for r in results:
        rows.append([label(r), r["network"], str(r["network_steps"]), fmt(r["seconds"]),
                     fmt(r["wall_seconds"]), fmt(r["steps_per_s"], 3), str(r["spikes"]),
                     fmt(r.get("build_run_seconds"), 3)])
    out = [render(cols, rows)]
    cols = ["network", "Brian2 mode", "Brian2 CPU s", "f64: x faster (CPU)",
            "fixed: x faster (CPU)", "f64: x faster (wall)", "fixed: x faster (wall)"]
    rows = [[s["network"], s["brian2"], fmt(s["brian2_seconds"]), fmt(s["f64_cpu"], 3),
             fmt(s["fixed_cpu"], 3), fmt(s["f64_wall"], 3), fmt(s["fixed_wall"], 3)]
            for s in speedups]
    out.append(render(cols, rows))
    return "\n\n".join(out)


def render(cols, rows):
    widths = [max(len(c), *(len(r[i]) for r in rows)) for i, c in enumerate(cols)]
    line = lambda cells: "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths)) + " |"
    return "\n".join([line(cols), "|" + "|".join("-" * (w + 2) for w in widths) + "|"]
                     + [line(r) for r in rows])


def compare_trains(flybrain_path, brian2_path):
    """How far two spike trains ('step neuron' lines) agree."""
    def load(path):
        with open(path) as f:
            return [tuple(map(int, line.split())) for line in f if line.strip()]
    a, b = load(flybrain_path), load(brian2_path)
    prefix = 0
    while prefix < min(len(a), len(b)) and a[prefix] == b[prefix]:
        prefix += 1
    first = None
    if prefix < max(len(a), len(b)):
        first = min(x[prefix][0] for x in (a, b) if prefix < len(x))
    return dict(flybrain_spikes=len(a), brian2_spikes=len(b), identical_prefix=prefix,
                first_difference_step=first)


def ratio(a, b):
    return a / b if a and b else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join("runs", "bench", "brian2.json"))
    ap.add_argument("--mb-robot-steps", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--modes", default=",".join(BRIAN2_MODES),
                    help="Brian2 modes, comma-separated, of: " + ", ".join(BRIAN2_MODES))
    ap.add_argument("--min-seconds", type=float, default=2.0,
                    help="flybrain: time each network for at least this long")
    args = ap.parse_args()
    modes = [m for m in args.modes.split(",") if m]
    for m in modes:
        if m not in BRIAN2_MODES:
            sys.exit(f"unknown mode {m!r}; known: {', '.join(BRIAN2_MODES)}")

    started = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    info = machine()
    info["std_clock_call"] = clock_probe()
    out_dir = os.path.dirname(os.path.abspath(args.out))
    os.makedirs(out_dir, exist_ok=True)
    noise_file = os.path.join(out_dir, "bsn_noise.f64")

    # flybrain
    text = run(["cargo", "run", "--release", "-q", "-p", "brain-core", "--example",
                "network_bench", "--", "--mb-robot-steps", str(args.mb_robot_steps),
                "--seed", str(args.seed), "--min-seconds", str(args.min_seconds),
                "--dump-bsn-noise", noise_file, "--dump-spikes", out_dir], cwd=ROOT)
    results = json_lines(text)

    # Brian2, one process per network and mode
    script = os.path.join(HERE, "brian2_networks.py")
    common = ["--mb-robot-steps", str(args.mb_robot_steps), "--seed", str(args.seed)]
    for network in ["mb", "bsn"]:
        for m in modes:
            build = tempfile.mkdtemp(prefix=f"brian2-{network}-{m}-")
            try:
                lines = json_lines(run([sys.executable, script, "--network", network,
                                        "--build-dir", build] + BRIAN2_MODES[m] + common))
            finally:
                shutil.rmtree(build, ignore_errors=True)
            results += lines

    # The check: same inputs, same work. Spike counts of every timed run against flybrain's
    # f64 run; and the spike trains of untimed Brian2 runs (numpy code generation: nothing
    # to compile) against flybrain's, the MB as it is (deterministic), the BSN driven by
    # flybrain's own noise samples.
    ref = {r["network"]: r for r in results if r["tool"] == "flybrain" and r["mode"] == "f64"}
    counts = [dict(network=r["network"], brian2=label(r), noise=r.get("noise", "none"),
                   identical=r["spikes_by_neuron"] == ref[r["network"]]["spikes_by_neuron"],
                   flybrain_f64=ref[r["network"]]["spikes_by_neuron"],
                   brian2_spikes=r["spikes_by_neuron"])
              for r in results if r["tool"] == "brian2"]
    trains = []
    for network, extra in [("mb", []), ("bsn", ["--noise-file", noise_file])]:
        path = os.path.join(out_dir, f"brian2_{network}_spikes.txt")
        run([sys.executable, script, "--network", network, "--mode", "runtime",
             "--runtime-target", "numpy", "--repeats", "0", "--dump-spikes", path]
            + extra + common)
        trains.append(dict(network=network, noise="flybrain" if extra else "none",
                           **compare_trains(os.path.join(out_dir, f"{network}_spikes.txt"),
                                            path)))

    fly = {(r["network"], r["mode"]): r for r in results if r["tool"] == "flybrain"}
    speedups = []
    for r in results:
        if r["tool"] != "brian2":
            continue
        f64, fixed = fly[(r["network"], "f64")], fly[(r["network"], "fixed")]
        speedups.append(dict(
            network=r["network"], brian2=label(r), brian2_seconds=r["seconds"],
            f64_cpu=ratio(r["seconds"], f64["seconds"]),
            fixed_cpu=ratio(r["seconds"], fixed["seconds"]),
            f64_wall=ratio(r["wall_seconds"], f64["wall_seconds"]),
            fixed_wall=ratio(r["wall_seconds"], fixed["wall_seconds"])))

    print(table(results, speedups))
    print()
    print("Same work: spikes per neuron, flybrain f64 against each Brian2 run")
    for c in counts:
        same = "identical" if c["identical"] else "differ"
        print(f"  {c['network']:<4} {c['brian2']:<34} noise {c['noise']:<6} {same:<9} "
              f"flybrain {list(c['flybrain_f64'].values())} "
              f"Brian2 {list(c['brian2_spikes'].values())}")
    print("Spike trains, flybrain f64 against Brian2 (runtime, numpy), same inputs:")
    for t in trains:
        if t["first_difference_step"] is None:
            print(f"  {t['network']:<4} identical: all {t['flybrain_spikes']} spikes of "
                  f"{t['flybrain_spikes']} at the same network steps")
        else:
            print(f"  {t['network']:<4} noise {t['noise']}: the first {t['identical_prefix']} "
                  f"spikes identical; first difference at network step "
                  f"{t['first_difference_step']}; totals {t['flybrain_spikes']} (flybrain) "
                  f"and {t['brian2_spikes']} (Brian2)")
    probe = info["std_clock_call"]
    print()
    print(f"Machine: {info['cpu_model']}, {info['cores']} cores, load {info['loadavg_at_start']}; "
          f"Python {info['python']}, Brian2 {info['brian2']}, numpy {info['numpy']}, "
          f"Cython {info['cython']}; {info['rustc']}")
    if probe:
        print(f"One std::clock() call (Brian2's standalone loop makes one per time step): "
              f"{probe['cpu_ns']:.0f} ns CPU, {probe['wall_ns']:.0f} ns wall")

    command = "python3 bench/compare.py " + " ".join(sys.argv[1:])
    with open(args.out, "w") as f:
        json.dump(dict(started=started, command=command.strip(), machine=info,
                       results=results, speedups=speedups, spike_counts=counts,
                       spike_trains=trains), f, indent=2)
    log(f"wrote {args.out}")


if __name__ == "__main__":
    main()
