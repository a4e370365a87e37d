#!/usr/bin/env python3
"""The performance suite behind scripts/bench: runs every benchmark of the project side by side
with its peer in one go, prints one table of the goals and the figures, and writes it to
BENCH.md (the page the README links to). Run through scripts/bench, which builds aml first.

Figures: the simulator jobs against MuJoCo and PyBullet (scripts/bench-sim, which runs the
peers), the language workloads against CPython and numpy (scripts/bench-lang), trace cost,
the classic tasks' speed against real time, `aml run` start-up against importing mujoco, and
the peak memory of a long traced palletizing loop against a short one, what a traced run killed
outright loses, the Python bindings (shells in two threads against one, from a release
wheel), collision-free motion planning against OMPL (scripts/bench_motion.py), and the
planner against pyperplan (scripts/bench_plan.py).
"""
import datetime
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time

REPO = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
TARGET = os.environ.get("CARGO_TARGET_DIR", os.path.join(REPO, "target"))
AML = os.path.join(TARGET, "release", "aml")
RUNS = int(os.environ.get("AML_BENCH_RUNS", "5"))
# Our simulator jobs take a fraction of a second and vary by tens of percent from run to run
# on a small VM (the trace's cost most), so they get three times the runs.
SIM_RUNS = max(3 * RUNS, 6)


def run_measured(command, cwd=REPO):
    """Runs a command; returns (wall seconds, stdout)."""
    start = time.perf_counter()
    child = subprocess.Popen(command, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    out, err = child.communicate()
    wall = time.perf_counter() - start
    if child.returncode != 0:
        sys.exit(f"{' '.join(command)} failed ({child.returncode}):\n{err}")
    return wall, out


def peak_rss(command):
    """Peak RSS (kB) of one command, measured in a fresh Python process so that earlier
    children do not count."""
    probe = (
        "import resource, subprocess, sys\n"
        "subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL)\n"
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)\n"
    )
    out = subprocess.run([sys.executable, "-c", probe] + command, cwd=REPO, capture_output=True, text=True, check=True)
    return int(out.stdout.strip().splitlines()[-1])


def killed_run_losses(tmp, kills):
    """Kills the traced palletizing loop with SIGKILL at random simulated times and returns
    what each trace lost (s). The loop (scripts/sim-jobs/pick_place_loop.aml, with a check
    after every move) prints its time and 256 kB more once past the chosen time: with nobody
    reading its output it stops inside that DISPLAY, at a known simulated time, and is killed
    there at once, the writer as far behind as it was. The loss is that time less the last
    /joints message the file holds (`aml replay --json`, which reads a trace cut short)."""
    import random
    import signal
    with open(os.path.join(REPO, "scripts", "sim-jobs", "pick_place_loop.aml")) as f:
        program = f.read()
    move = "MOVEF(<POINT + <0, 0, HEIGHT + 0.55>, DOWN>);"
    if move not in program:
        sys.exit("pick_place_loop.aml no longer has the move the kill benchmark hooks")
    program = program.replace(move, move + "\n  IF TIME() GE KILL_AT THEN STOP_HERE();")
    probe = os.path.join(tmp, "killed_loop.aml")
    with open(probe, "w") as f:
        f.write("STOP_HERE: SUBR;\n  PAD: NEW 'x';\n  I: NEW 0;\n  FOR I = 1 TO 18 DO PAD = PAD | PAD;\n"
                "  DISPLAY('at ', TIME(), ' ', PAD);\nEND;\n" + program)
    losses = []
    chooser = random.Random(17)
    for kill in range(kills):
        when = os.path.join(tmp, "kill_at.aml")
        with open(when, "w") as f:
            f.write(f"DURATION = 100;\nKILL_AT = {chooser.uniform(1, 80):.3f};\n")
        trace = os.path.join(tmp, "killed.mcap")
        child = subprocess.Popen([AML, "run", "--trace", trace, when, probe], cwd=REPO, stdout=subprocess.PIPE,
                                 stderr=subprocess.DEVNULL)
        head = child.stdout.read(40)
        child.send_signal(signal.SIGKILL)
        child.wait()
        killed = float(head.split()[1])
        answer = subprocess.run([AML, "replay", "--json", trace], cwd=REPO, stdin=subprocess.DEVNULL,
                                capture_output=True, text=True)
        kept = json.loads(answer.stdout.splitlines()[0])["duration_s"]
        print(f"  killed at {killed:.3f} s simulated; the trace holds up to {kept:.3f} s", flush=True)
        losses.append(killed - kept)
        os.remove(trace)
    return losses


def section(title):
    print(f"\n== {title}", flush=True)


def main():
    rows = []  # (area, what, ours, peer, ratio/figure, goal, met)
    tmp = tempfile.mkdtemp(prefix="aml-bench-")

    section("simulator jobs (scripts/bench-sim, with the peers)")
    sim = subprocess.run([os.path.join(REPO, "scripts", "bench-sim")], cwd=REPO, capture_output=True, text=True,
                         env=dict(os.environ, AML_BENCH_RUNS=str(SIM_RUNS)))
    print(sim.stdout[-4000:])
    if sim.returncode != 0:
        sys.exit(f"bench-sim failed:\n{sim.stderr}")
    for line in sim.stdout.splitlines():
        m = re.match(r"(\S+)\s+(\d+)\s+(\d+)\s+([\d.]+)x", line)
        if m:
            job, ours, mujoco, ratio = m.group(1), int(m.group(2)), int(m.group(3)), float(m.group(4))
            goal = "2x MuJoCo" if job != "A_arm" else "(no goal)"
            met = ratio >= 2.0 if job != "A_arm" else None
            rows.append(("simulator", job + " steps/s", f"{ours:,}", f"MuJoCo {mujoco:,}", f"{ratio:.2f}x", goal, met))
        m = re.match(r"\s+(\S+): \+([\d.]+) % run time; trace ([\d.]+) MB, (\d+) kB", line)
        if m:
            job, cost, mb, kbs = m.group(1), float(m.group(2)), float(m.group(3)), int(m.group(4))
            # Issue 22's goals: at most +10 % for job B (grasp and carry), +50 % for job A
            # (free motion, where a tick is cheaper than the trace's work for it).
            limit = 10 if job.startswith("B") else 50
            rows.append(("trace", f"{job} recording cost", f"+{cost:.1f} %", "trace off", "", f"<= {limit} %",
                         cost <= limit))
            rows.append(("trace", f"{job} trace size", f"{mb:.2f} MB", "", f"{kbs} kB per sim s",
                         "< 20 MB (job B)" if job.startswith("B") else "", mb < 20 if job.startswith("B") else None))

    section("language (scripts/bench-lang)")
    lang = subprocess.run([os.path.join(REPO, "scripts", "bench-lang")], cwd=REPO, capture_output=True, text=True,
                          env=dict(os.environ, AML_BENCH_RUNS=str(RUNS)))
    print(lang.stdout)
    if lang.returncode != 0:
        sys.exit(f"bench-lang failed:\n{lang.stderr}")
    for line in lang.stdout.splitlines():
        m = re.match(r"(.{34}) +([\d.]+) +([\d.]+) +([\d.]+)x +(\S+)", line)
        if m:
            name, ours, peer, ratio, who = m.group(1).strip(), m.group(2), m.group(3), float(m.group(4)), m.group(5)
            if who in ("Lua", "tree-walker"):
                goal, met = "", None
            elif name.startswith("fib"):
                # Calls: issue 24's goal (stretch 3x).
                goal, met = "2x CPython", ratio >= 2
            elif "FOR" in name:
                goal, met = "(no goal)", None
            elif who == "CPython":
                goal, met = "10x CPython", ratio >= 10
            else:
                goal, met = "faster than numpy", ratio > 1
            rows.append(("language", name, f"{ours} ms", f"{who} {peer} ms", f"{ratio:.2f}x", goal, met))

    def step_rates(job, name, options=()):
        """Median ticks per wall second of `job` run with NAME = 1 and with NAME = 2."""
        rates = {1: [], 2: []}
        for _ in range(RUNS):
            for value in (1, 2):
                setting = os.path.join(tmp, f"{name.lower()}{value}.aml")
                with open(setting, "w") as f:
                    f.write(f"{name} = {value};\n")
                wall, out = run_measured([AML, "run", *options, setting, job])
                rates[value].append(int(re.findall(r"ticks (\d+)", out)[-1]) / wall)
        return statistics.median(rates[1]), statistics.median(rates[2])

    section("concurrency (scripts/sim-jobs/cobegin.aml): COBEGIN's step rate")
    one, two = step_rates("scripts/sim-jobs/cobegin.aml", "BRANCHES")
    print(f"one branch (the arm): {one:,.0f} ticks/s; two branches (the arm, the gripper beside it): {two:,.0f} ticks/s")
    rows.append(("concurrency", "COBEGIN, two branches vs one (one arm)", f"{two:,.0f} ticks/s", f"one branch {one:,.0f}",
                 f"{two / one:.2f}x", ">= 0.9x", two / one >= 0.9))

    section("two arms (scripts/sim-jobs/dual.aml on robots/dual): the step rate with both arms moving")
    dual = ["--robot", "robots/dual/dual.toml", "--world", "robots/dual/workcell.toml"]
    one, two = step_rates("scripts/sim-jobs/dual.aml", "ARMS", dual)
    print(f"one arm moving (one branch): {one:,.0f} ticks/s; both arms (two branches): {two:,.0f} ticks/s")
    rows.append(("concurrency", "two arms moving in two branches vs one arm in one (robots/dual)", f"{two:,.0f} ticks/s",
                 f"one arm {one:,.0f}", f"{two / one:.2f}x", ">= 0.9x", two / one >= 0.9))

    section("classic tasks, traced, against real time")
    tasks = [("insertion", "scripts/insert.aml", r"done at ([\d.]+) s"),
             ("palletizing", "scripts/palletize.aml", r"in ([\d.]+) s"),
             ("Tower of Hanoi", "scripts/hanoi.aml", r"after ([\d.]+) s")]
    for name, script, pattern in tasks:
        walls, simulated = [], 0.0
        for _ in range(RUNS):
            wall, out = run_measured([AML, "run", "--trace", os.path.join(tmp, "task.mcap"), script])
            walls.append(wall)
            simulated = float(re.findall(pattern, out)[-1])
        factor = simulated / statistics.median(walls)
        print(f"{name}: {simulated:.1f} s simulated in {statistics.median(walls):.3f} s: {factor:.0f}x real time")
        rows.append(("tasks", f"{name} end to end, traced", f"{factor:.0f}x real time", "", f"{simulated:.0f} s simulated",
                     ">= 100x", factor >= 100))

    section("start-up")
    one = os.path.join(tmp, "one.aml")
    with open(one, "w") as f:
        f.write("DISPLAY(1 + 2);\n")
    ours = statistics.median(run_measured([AML, "run", one])[0] for _ in range(max(RUNS, 5)))
    peer_python = os.path.join(os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "aml-peer-venv", "bin", "python")
    mujoco = statistics.median(run_measured([peer_python, "-c", "import mujoco"])[0] for _ in range(max(RUNS, 5)))
    print(f"aml run (one line): {ours * 1e3:.1f} ms; python3 -c 'import mujoco': {mujoco * 1e3:.1f} ms")
    rows.append(("start-up", "aml run, a one-line program", f"{ours * 1e3:.1f} ms", f"import mujoco {mujoco * 1e3:.0f} ms",
                 f"{mujoco / ours:.1f}x", "<= 50 ms", ours <= 0.05))

    section("Python bindings (scripts/bench_py.py, a release wheel)")
    venv = os.path.join(TARGET, "bench-py-venv")
    python = os.path.join(venv, "bin", "python")
    if not os.path.exists(os.path.join(venv, "bin", "maturin")):
        subprocess.run([sys.executable, "-m", "venv", venv], check=True)
        subprocess.run([python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "maturin==1.16.0",
                        "numpy"], check=True)
    wheels = os.path.join(TARGET, "bench-wheels")
    subprocess.run([os.path.join(venv, "bin", "maturin"), "build", "--quiet", "--release", "--locked", "-m",
                    "crates/aml-py/Cargo.toml", "--out", wheels], cwd=REPO, check=True)
    wheel = max((os.path.join(wheels, w) for w in os.listdir(wheels)), key=os.path.getmtime)
    subprocess.run([python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "--force-reinstall",
                    "--no-deps", wheel], check=True)
    figures = json.loads(run_measured([python, "scripts/bench_py.py", "--runs", str(RUNS)])[1])
    one, two = figures["one_thread_s"], figures["two_threads_s"]
    cli = statistics.median(run_measured([AML, "run", "scripts/insert.aml"])[0] for _ in range(RUNS))
    print(f"insertion from Python: one thread {one:.3f} s, two threads at once {two:.3f} s "
          f"({two / one:.2f}x one thread's time); aml run {cli:.3f} s; "
          f"a Python function called from AML: {figures['callback_s'] * 1e6:.1f} us per call")
    rows.append(("python", "two Shells in two threads vs one (insertion)", f"{two:.3f} s", f"one thread {one:.3f} s",
                 f"{two / one:.2f}x", "< 1.5x (GIL released)", two / one < 1.5))
    rows.append(("python", "insertion from Python vs aml run", f"{one:.3f} s", f"aml run {cli:.3f} s",
                 f"{one / cli:.2f}x", "", None))
    rows.append(("python", "a Python function called from AML", f"{figures['callback_s'] * 1e6:.1f} us/call", "", "",
                 "", None))

    section("sweeps (scripts/bench_sweep.py, a release wheel, Ray on this machine)")
    subprocess.run([python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "ray==2.61.0"],
                   check=True)
    sweeps = json.loads(run_measured([python, "scripts/bench_sweep.py", "--aml", AML])[1])
    print(json.dumps(sweeps, indent=1))
    for name in ("process", "ray"):
        one, two = sweeps[f"{name}_1_runs_per_s"], sweeps[f"{name}_2_runs_per_s"]
        rows.append(("sweep", f"{name} backend, 2 workers vs 1 (insertion runs/s)", f"{two:.1f}/s", f"1 worker {one:.1f}/s",
                     f"{two / one:.2f}x", ">= 1.8x", two / one >= 1.8))
    rows.append(("sweep", "two aml run at once vs one after the other", "", "", f"{sweeps['two_aml_runs_speedup']:.2f}x",
                 "(the machine's ceiling)", None))
    for name in ("process", "ray"):
        overhead, inside = sweeps[f"{name}_overhead_s"], sweeps[f"{name}_over_engine_s"]
        rows.append(("sweep", f"{name} backend, overhead per run vs aml run", f"{overhead * 1e3:+.1f} ms",
                     f"aml run {sweeps['aml_run_s'] * 1e3:.0f} ms", f"{inside * 1e3:+.1f} ms over the run itself",
                     "<= 20 ms" if name == "ray" else "", overhead <= 0.02 if name == "ray" else None))

    section("memory over run length (traced palletizing loop)")
    peaks = {}
    for minutes in (6, 60):
        duration = os.path.join(tmp, f"d{minutes}.aml")
        with open(duration, "w") as f:
            f.write(f"DURATION = {minutes * 60};\n")
        trace = os.path.join(tmp, f"loop{minutes}.mcap")
        peaks[minutes] = peak_rss([AML, "run", "--trace", trace, duration, "scripts/sim-jobs/pick_place_loop.aml"])
        size = os.path.getsize(trace)
        os.remove(trace)
        print(f"{minutes} min simulated: peak RSS {peaks[minutes] / 1024:.1f} MB (trace {size / 1e6:.0f} MB)")
    growth = peaks[60] / peaks[6]
    rows.append(("memory", "peak RSS, 1 h vs 6 min traced", f"{peaks[60] / 1024:.1f} MB", f"6 min {peaks[6] / 1024:.1f} MB",
                 f"{growth:.2f}x", "flat (< 1.2x)", growth < 1.2))

    section("a traced run killed outright (SIGKILL at random times, palletizing loop)")
    losses = killed_run_losses(tmp, max(2 * RUNS, 10))
    print(f"lost {statistics.median(losses) * 1e3:.0f} ms median, {max(losses) * 1e3:.0f} ms at most "
          f"over {len(losses)} kills")
    rows.append(("trace", "simulated time a killed run loses", f"{max(losses) * 1e3:.0f} ms at most",
                 "", f"median {statistics.median(losses) * 1e3:.0f} ms, {len(losses)} kills", "< 100 ms",
                 max(losses) < 0.1))

    section("motion planning (scripts/bench_motion.py, the release wheel, beside OMPL's RRT-Connect)")
    subprocess.run([python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "ompl==2.0.1"],
                   check=True)
    motion = subprocess.run([python, "scripts/bench_motion.py"], cwd=REPO, capture_output=True, text=True)
    if motion.returncode != 0:
        sys.exit(f"bench_motion failed:\n{motion.stderr[-3000:]}")
    figures = json.loads(motion.stdout.strip().splitlines()[-1])
    print(json.dumps(figures, indent=1))
    n = figures["queries"]
    ours, peer, loose = figures["ours"], figures["ompl"], figures["ompl_default"]
    rows.append(("motion", f"queries solved ({n} in tests/worlds/obstacles.toml, six joints)", f"{ours['solved']}/{n}",
                 f"OMPL {peer['solved']}/{n}", "", "every one OMPL solves", figures["solved_by_ompl_not_ours"] == 0))
    rows.append(("motion", "median planning time, the same clearance guarantee", f"{ours['median_s'] * 1e3:.1f} ms",
                 f"OMPL {peer['median_s'] * 1e3:.1f} ms", f"{peer['median_s'] / ours['median_s']:.2f}x", "<= OMPL's",
                 ours["median_s"] <= peer["median_s"]))
    rows.append(("motion", "median planning time, OMPL at its default resolution (1 % of the extent)",
                 f"{ours['median_s'] * 1e3:.1f} ms", f"OMPL {loose['median_s'] * 1e3:.1f} ms",
                 f"{loose['median_s'] / ours['median_s']:.2f}x", "<= OMPL's", ours["median_s"] <= loose["median_s"]))
    rows.append(("motion", "path length (median of ours / OMPL's, after its simplification)",
                 f"{ours['median_length']:.1f}", f"OMPL {peer['median_length']:.1f}", f"{figures['median_length_ratio']:.2f}x",
                 "<= 1.2x", figures["median_length_ratio"] <= 1.2))
    rows.append(("motion", "paths that touch the world (checked 400 times a segment)",
                 str(ours["touching"]), f"OMPL {peer['touching']}, at default resolution {loose['touching']}", "", "0",
                 ours["touching"] == 0))

    section("planning (scripts/bench_plan.py, beside pyperplan)")
    planning = subprocess.run([sys.executable, os.path.join(REPO, "scripts", "bench_plan.py"), "--aml", AML],
                              cwd=REPO, capture_output=True, text=True)
    print(planning.stdout[-3000:])
    if planning.returncode != 0:
        sys.exit(f"bench_plan failed:\n{planning.stderr}")
    for line in planning.stdout.splitlines():
        m = re.match(r"RESULT (\w+): coverage aml (\d+)/(\d+) pyperplan (\d+)/\d+; both (\d+): median aml ([\d.]+) s "
                     r"pyperplan ([\d.]+) s; total aml ([\d.]+) s pyperplan ([\d.]+) s \(([\d.]+)x\); plans longer (\d+)", line)
        if m:
            config, ours, n, peer, both = m.group(1), int(m.group(2)), int(m.group(3)), int(m.group(4)), int(m.group(5))
            ratio, longer = float(m.group(10)), int(m.group(11))
            rows.append(("planning", f"{config} coverage", f"{ours}/{n}", f"pyperplan {peer}/{n}", "", ">= pyperplan",
                         ours >= peer))
            rows.append(("planning", f"{config} total time, {both} tasks both solve", f"{m.group(8)} s",
                         f"pyperplan {m.group(9)} s", f"{ratio:.1f}x", ">= 10x", ratio >= 10))
            if config == "optimal":
                rows.append(("planning", "optimal plans longer than pyperplan's", str(longer), "", "", "0", longer == 0))

    versions = subprocess.run([peer_python, "-c", "import mujoco, pybullet; print('MuJoCo', mujoco.__version__)"],
                              capture_output=True, text=True).stdout.strip().splitlines()
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
    header = [
        "# Benchmarks",
        "",
        f"Generated by `scripts/bench` on {datetime.date.today().isoformat()}: {platform.machine()}, {os.cpu_count()} cores, "
        f"{cpu}; Python {platform.python_version()}; {versions[-1] if versions else ''}; medians of {RUNS} runs "
        f"(our simulator jobs of {SIM_RUNS}, half before and half after the peers). Rerun `scripts/bench` to reproduce; "
        "figures move by about 10 % between runs.",
        "",
        "| area | figure | ours | peer | ratio | goal | met |",
        "|---|---|---|---|---|---|---|",
    ]
    lines = header + [
        f"| {a} | {w} | {o} | {p} | {r} | {g} | {'yes' if m else ('no' if m is not None else '')} |"
        for a, w, o, p, r, g, m in rows
    ]
    table = "\n".join(lines) + "\n"
    print("\n" + table)
    with open(os.path.join(REPO, "BENCH.md"), "w") as f:
        f.write(table)
    print("wrote BENCH.md")
    # The README shows the same table, between its markers.
    readme_path = os.path.join(REPO, "README.md")
    with open(readme_path) as f:
        readme = f.read()
    begin, end = "<!-- bench:begin (written by scripts/bench) -->\n", "<!-- bench:end -->\n"
    if begin in readme and end in readme:
        head, rest = readme.split(begin, 1)
        tail = rest.split(end, 1)[1]
        with open(readme_path, "w") as f:
            f.write(head + begin + "\n".join(lines[2:]) + "\n" + end + tail)
        print("updated the table in README.md")


if __name__ == "__main__":
    main()
