"""flathand from Python: plan Example 6, read its columns as numpy arrays, check the physics with
numpy, write and re-verify the plan directory, and plan many hands in parallel.

Run from the repository root after `pip install .`:

    python examples/python_quickstart.py [--many N] [--out DIR]

Each block works as a notebook cell.
"""

import argparse
import os
import tempfile
import time

import numpy as np

import flathand

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--hand", default="hands/special_hand.toml")
parser.add_argument("--many", type=int, default=100, help="plans for the plan_many timing")
parser.add_argument("--out", default=None, help="plan directory to write (default: a temporary one)")
args = parser.parse_args()

# %% Plan a hand file: every check of its structure passed, or an exception says why.
plan = flathand.plan(args.hand)
tr = plan.trajectory  # dict: column name -> numpy array (SI units, docs/output-contract.md)
print(plan, "—", len(plan.report["checks"]), "checks passed")

# %% The object's Newton equation m p̈ = −m g e_z + Σ f_i, checked here with numpy alone.
m, fingers = plan.hand["object"]["mass"], len(plan.hand["fingers"])
forces = np.stack([sum(tr[f"f{i}_{a}"] for i in range(1, fingers + 1)) for a in "xyz"])
accel = np.stack([tr[f"{a}_o_ddot"] for a in "xyz"])
residual = m * accel + np.array([[0.0], [0.0], [m * 9.81]]) - forces
print(f"Newton residual (numpy): {np.abs(residual).max():.2e} N")

# %% Does every finger push? (f_i · n_i > 0, constraint (25))
for i in range(1, fingers + 1):
    normal = sum(tr[f"f{i}_{a}"] * tr[f"n{i}_{a}"] for a in "xyz")
    print(f"finger {i}: min f·n = {normal.min():.4f} N, peak |tau{i}_1| = {abs(tr[f'tau{i}_1']).max():.3f} N")

# %% The plan between samples, and as a DataFrame when pandas is installed.
print("z_o at t = 0.5005 s:", plan.at(0.5005)["z_o"])
try:
    print(plan.to_pandas()[["t", "x_o", "y_o", "z_o"]].describe().loc[["min", "max"]])
except ImportError:
    print("(pandas not installed: to_pandas() skipped)")

# %% Write the output contract and verify it from the files alone.
out = args.out or os.path.join(tempfile.mkdtemp(), "plan")
plan.write(out)
print(f"wrote {out}; verify:", "passed" if flathand.verify(out)["passed"] else "FAILED")

# %% Bad input is a ValueError with one line naming the field.
try:
    flathand.plan({**plan.hand, "object": {**plan.hand["object"], "radius": -1.0}})
except ValueError as error:
    print("refused:", error)

# %% Many plans in parallel (the GIL is released; threads=None uses every core).
hands = [args.hand] * args.many
for threads in (1, None):
    start, cpu = time.perf_counter(), time.process_time()
    plans = flathand.plan_many(hands, threads=threads)
    elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu
    print(f"plan_many: {len(plans)} plans, threads={threads}: {elapsed:.2f} s wall, "
          f"{cpu:.2f} s CPU ({cpu / elapsed:.2f} cores busy on average)")
