#!/usr/bin/env python3
"""The same tension QPs solved by peers, timed in the same run as cdpr-wfw.

    python3 benches/peers.py [CONFIG] [--step S] [--rounds R]

Creates a virtual environment under target/peers-venv with numpy, cvxpy and quadprog
when they are missing, exports the QPs of the grid with examples/dump_qp.rs, solves
every one with cvxpy (parametrised problem, solved repeatedly: its fast path) and with
quadprog called directly, checks their verdicts and tensions against cdpr-wfw's CSV,
and prints per-point times and ratios to cdpr-wfw's own, two ways: the whole per-point
work without output (examples/dump_qp.rs --rate: kinematics, structure matrix,
distribution, record), and analyze --threads 1 with the CSV written (startup excluded by
subtracting an empty run). Every solver is timed in each of R rounds (default 3), the
solvers taking turns, and the fastest round of each is reported: on a shared machine
the other tenants only ever add time, and taking turns exposes every solver to the same
spells.
"""
import os, subprocess, sys, time, venv

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENV = os.path.join(ROOT, "target", "peers-venv")


def ensure_venv():
    py = os.path.join(VENV, "bin", "python")
    has_pip = os.path.exists(py) and subprocess.run([py, "-m", "pip", "--version"], capture_output=True).returncode == 0
    if not has_pip:
        venv.create(VENV, with_pip=True, clear=True)
    probe = subprocess.run([py, "-c", "import numpy, cvxpy, quadprog"], capture_output=True)
    if probe.returncode != 0:
        subprocess.check_call([py, "-m", "pip", "install", "--quiet", "numpy", "cvxpy", "quadprog"])
    return py


def main():
    args = sys.argv[1:]
    config = args[0] if args and not args[0].startswith("--") else "configs/paper.toml"
    step = args[args.index("--step") + 1] if "--step" in args else "0.1"
    rounds = int(args[args.index("--rounds") + 1]) if "--rounds" in args else 3
    if rounds < 1:
        sys.exit("peers.py: --rounds must be at least 1")
    if os.environ.get("CDPR_PEERS_INNER") != "1":
        py = ensure_venv()
        env = dict(os.environ, CDPR_PEERS_INNER="1")
        sys.exit(subprocess.call([py, os.path.abspath(__file__), config, "--step", step, "--rounds", str(rounds)],
                                 env=env, cwd=ROOT))

    import numpy as np
    import cvxpy as cp
    import quadprog

    # One load case, the same for every solver: 100 m/s^2 along X.
    sets = ["--set", "cable.model=rigid", "--set", f"grid.step={step}", "--accel", "100,0,0"]
    subprocess.check_call(["cargo", "build", "--release", "--quiet", "--example", "dump_qp"], cwd=ROOT)
    dump = subprocess.run([os.path.join(ROOT, "target/release/examples/dump_qp"), config] + sets,
                          capture_output=True, text=True, check=True).stdout
    rows = [list(map(float, l.split(","))) for l in dump.splitlines()]
    n = (len(rows[0]) - 11) // 6
    probs = [(r[:3], r[3], r[4], np.array(r[5:11]), np.array(r[11:]).reshape(n, 6).T) for r in rows]

    # cdpr-wfw on the same grid, one thread, first load case only.
    bin_ = os.path.join(ROOT, "target/release/cdpr-wfw")
    subprocess.check_call(["cargo", "build", "--release", "--quiet"], cwd=ROOT)
    # Our own time per point on a finer grid of the same box (enough points that process
    # start is negligible): 5 mm for the exact method, 20 mm for clarabel.
    def time_ours(method, fine):
        out = os.path.join(ROOT, "target", f"peers-{method}-timing.csv")
        timing = ["--set", "cable.model=rigid", "--set", f"grid.step={fine}", "--accel", "100,0,0"]
        cmd = [bin_, "analyze", config, "--threads", "1", "--quiet", "--solver", method, "-o", out] + timing
        t0 = time.perf_counter(); subprocess.check_call(cmd, stderr=subprocess.DEVNULL); t1 = time.perf_counter()
        with open(out) as f:
            points = sum(1 for _ in f) - 1
        empty = [bin_, "analyze", config, "--threads", "1", "--quiet", "-o", out + ".0",
                 "--set", "cable.model=rigid", "--set", "grid.x=[0,0]", "--set", "grid.y=[0,0]", "--set", "grid.z=[0.4,0.4]"]
        t2 = time.perf_counter(); subprocess.check_call(empty, stderr=subprocess.DEVNULL); t3 = time.perf_counter()
        return ((t1 - t0) - (t3 - t2)) / points
    # Our verdicts on the peers' own grid.
    subprocess.check_call([bin_, "analyze", config, "--quiet", "-o", os.path.join(ROOT, "target", "peers-auto.csv")] + sets,
                          stderr=subprocess.DEVNULL)
    # Our verdicts and tensions for the same load case.
    import csv
    ref = {}
    with open(os.path.join(ROOT, "target", "peers-auto.csv"), newline="") as f:
        rows_ = csv.reader(f)
        header = next(rows_)
        ti = [header.index(f"t{i + 1}") for i in range(n)]
        for v in rows_:
            key = tuple(round(float(x), 9) for x in v[:3])
            ref[key] = None if v[3] != "true" else np.array([float(v[i]) for i in ti])

    # cvxpy, parametrised once, solved per point.
    Wp, wp = cp.Parameter((6, n)), cp.Parameter(6)
    lo, hi = cp.Parameter(n), cp.Parameter(n)
    t = cp.Variable(n)
    prob = cp.Problem(cp.Minimize(cp.sum_squares(t)), [Wp @ t == wp, t >= lo, t <= hi])
    def run_cvxpy(p):
        _, tmin, tmax, w, W = p
        Wp.value, wp.value, lo.value, hi.value = W, w, np.full(n, tmin), np.full(n, tmax)
        prob.solve()
        return None if prob.status not in ("optimal", "optimal_inaccurate") else np.array(t.value)

    G = np.eye(n); a = np.zeros(n)
    def run_quadprog(p):
        _, tmin, tmax, w, W = p
        C = np.hstack([W.T, np.eye(n), -np.eye(n)])
        b = np.concatenate([w, np.full(n, tmin), np.full(n, -tmax)])
        try:
            return quadprog.solve_qp(G, a, C, b, 6)[0]
        except ValueError:
            return None

    # The whole per-point work without output (kinematics, distribution, record), one
    # thread, on a finer grid of the same box: what the peers' per-QP times compare to.
    dump_bin = os.path.join(ROOT, "target/release/examples/dump_qp")
    def time_work(method, fine):
        rate = ["--set", "cable.model=rigid", "--set", f"grid.step={fine}", "--set", f'solver.method="{method}"',
                "--accel", "100,0,0", "--rate"]
        return float(subprocess.run([dump_bin, config] + rate, capture_output=True, text=True, check=True).stdout)

    peers = [("cvxpy (default QP solver, parametrised)", run_cvxpy), ("quadprog", run_quadprog)]
    mine_methods = [("auto", "0.005"), ("clarabel", "0.02")]
    best, results = {}, {}
    for k in range(rounds):
        # 20 mm for the exact method, 40 mm for clarabel (about 40 times slower).
        for key, method, fine in [("work", "auto", "0.02"), ("work clarabel", "clarabel", "0.04")]:
            dt = time_work(method, fine)
            best[key] = min(best.get(key, dt), dt)
        for method, fine in mine_methods:
            dt = time_ours(method, fine)
            best[method] = min(best.get(method, dt), dt)
        for name, fn in peers:
            t0 = time.perf_counter(); res = [fn(p) for p in probs]; dt = (time.perf_counter() - t0) / len(probs)
            best[name] = min(best.get(name, dt), dt)
            results[name] = res
        print(f"fastest after round {k + 1}: " + ", ".join(f"{m} {1e6 * v:.2f} us" for m, v in best.items()), file=sys.stderr)

    print(f"{len(probs)} QPs, {n} cables, grid step {step} m, config {config}; fastest of {rounds} rounds")
    print("| solver | us/point | verdicts differ from cdpr-wfw | max tension diff (N) "
          "| cdpr-wfw auto per-point work is faster by | cdpr-wfw auto with CSV is faster by |")
    print("|---|---|---|---|---|---|")
    for name, _ in peers:
        differ, maxd = 0, 0.0
        for p, r in zip(probs, results[name]):
            mine = ref.get(tuple(round(x, 9) for x in p[0]))
            if (mine is None) != (r is None):
                differ += 1
            elif r is not None:
                maxd = max(maxd, float(np.max(np.abs(np.clip(r, p[1], p[2]) - mine))))
        print(f"| {name} | {1e6 * best[name]:.1f} | {differ} | {maxd:.2e} "
              f"| {best[name] / best['work']:.0f}x | {best[name] / best['auto']:.0f}x |")
    print(f"| cdpr-wfw auto, per-point work (kinematics, distribution, record; one thread) "
          f"| {1e6 * best['work']:.2f} | - | - | 1x | - |")
    print(f"| cdpr-wfw clarabel, per-point work | {1e6 * best['work clarabel']:.2f} | - | - "
          f"| {best['work'] / best['work clarabel']:.3g}x | - |")
    for m, _ in mine_methods:
        print(f"| cdpr-wfw {m} with the CSV (analyze --threads 1) | {1e6 * best[m]:.2f} | - | - "
              f"| {best['work'] / best[m]:.3g}x | {best['auto'] / best[m]:.3g}x |")


if __name__ == "__main__":
    main()
