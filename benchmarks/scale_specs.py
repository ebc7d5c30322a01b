"""Synthetic plants for the scale benchmarks: q parameters in [0, 1], n states, B constant.

A chain ``x_i' = -x_i + x_{i+1}`` driven at its last state (controllable from u), whose
diagonal and last row move with the parameters: θ_k enters ``A[k mod n][k mod n]`` by
``-0.1 θ_k`` and ``A[n-1][k mod n]`` by ``0.05 θ_k``, so A is affine in θ and stays
Hurwitz on the box (it is upper triangular but for its last row, whose entries are
small). C reads the first state, a disturbance enters the last; LQR design. The
companion form of docs/benchmarks.md's round 3 behaves alike at small n but its
coefficients grow as binomials, which makes n = 40 ill-conditioned for any solver.

``python benchmarks/scale_specs.py Q N > spec.yaml`` writes one spec.
"""

from __future__ import annotations

import sys

__all__ = ["chain_spec"]


def _entry(i: int, j: int, q: int, n: int) -> str:
    base = -1.0 if i == j else (1.0 if j == i + 1 else 0.0)
    terms = [] if base == 0.0 else [repr(base)]
    for k in range(q):
        if i == j == k % n:
            terms.append(f"- p{k}/10")
        if i == n - 1 and j == k % n:
            terms.append(f"+ p{k}/20")
    if not terms:
        return "0"
    text = " ".join(terms).lstrip("+ ")
    return f'"{text}"' if len(terms) > 1 or text.startswith("-") and "p" in text else text


def chain_spec(q: int, n: int) -> str:
    """The YAML text of the q-parameter, n-state chain plant (B constant)."""
    lines = [f"name: chain_q{q}_n{n}", "parameters:"]
    lines += [f"  p{k}: [0, 1]" for k in range(q)]
    lines.append("states: [" + ", ".join(f"x{i + 1}" for i in range(n)) + "]")
    lines.append("inputs: [u]")
    lines.append("model:")
    rows = ["[" + ", ".join(_entry(i, j, q, n) for j in range(n)) + "]" for i in range(n)]
    lines.append("  A: [" + (",\n      ".join(rows)) + "]")
    unit = ["[0]"] * (n - 1) + ["[1]"]
    lines.append("  B: [" + ", ".join(unit) + "]")
    lines.append("  Bw: [" + ", ".join(unit) + "]")
    lines.append("  C: [[" + ", ".join(["1"] + ["0"] * (n - 1)) + "]]")
    lines.append("design: {method: lqr}")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.stdout.write(chain_spec(int(sys.argv[1]), int(sys.argv[2])))
