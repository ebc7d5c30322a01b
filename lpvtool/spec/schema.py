"""JSON Schema (draft 2020-12) of a plant spec, printed by ``lpvtool schema``.

The schema describes the *shape* of a spec: keys, types, which keys are required.
The loader (:func:`lpvtool.spec.load_spec`) checks more than a schema can say
(matrix sizes against n, m, p; expressions; min < max; definiteness) and is the
authority; the schema is for editors and for documentation. The loader takes
its key sets from this schema so that the two cannot drift apart.

Conventions used below:

* a *number* is a YAML number or an expression string in the constants (and,
  inside ``model``, the parameters), e.g. ``"1/(R*C)"``. Note that YAML 1.1
  reads ``47e-6`` (no dot) as a string: that is fine, it is parsed as an
  expression and stays exact;
* a *matrix* is a list of rows, each a list of numbers;
* a *weight* is ``identity``, a number c (meaning c·I) or a matrix.
"""

from __future__ import annotations

from typing import Any

from lpvtool.spec.types import CONDITION_REQUESTS

__all__ = ["DESIGN_METHODS", "DISCRETIZE_METHODS", "SPEC_SCHEMA", "SYNTHESIS_OBJECTIVES"]

#: The design methods a spec may ask for.
DESIGN_METHODS: tuple[str, ...] = ("lqr", "place", "gains", "synthesis", "none")
#: The discretisations ``discretize: {method: ...}`` offers (lpvtool.plant.discretize).
DISCRETIZE_METHODS: tuple[str, ...] = ("zoh",)
#: What ``method: synthesis`` optimises (lpvtool.synth).
SYNTHESIS_OBJECTIVES: tuple[str, ...] = (
    "l2_gain",
    "lq_cost",
    "decay",
    "feasible",
    "actuator_region",
)

_NAME_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*$"

_DEFS: dict[str, Any] = {
    "name": {
        "type": "string",
        "pattern": _NAME_PATTERN,
        "description": (
            "An ASCII Python identifier, not a keyword, not 'pi' and not a function "
            "name (abs, cos, exp, log, sin, sqrt, tan). All names of a spec "
            "(constants, parameters, states, inputs, outputs, disturbances) are distinct."
        ),
    },
    "range": {
        "type": "array",
        "prefixItems": [{"$ref": "#/$defs/number"}, {"$ref": "#/$defs/number"}],
        "minItems": 2,
        "maxItems": 2,
        "description": "[min, max] with min < max (numbers or expressions of constants).",
    },
    "names": {
        "type": "array",
        "items": {"$ref": "#/$defs/name"},
        "minItems": 1,
        "description": "A list of distinct names.",
    },
    "number": {
        "description": (
            "A finite real number, or a string holding an arithmetic expression: "
            "numbers, names, pi, + - * / ** (numeric exponent, |p| <= 64), parentheses "
            "and sin cos tan exp log sqrt abs of one argument. Numbers are read exactly "
            "from their decimal text."
        ),
        "anyOf": [{"type": "number"}, {"type": "string", "minLength": 1, "maxLength": 1000}],
    },
    "matrix": {
        "type": "array",
        "description": "A matrix as a list of rows; every row is a list of the same length.",
        "minItems": 1,
        "items": {
            "type": "array",
            "minItems": 1,
            "items": {"$ref": "#/$defs/number"},
        },
    },
    "weight": {
        "description": (
            "'identity' (the identity matrix), a number c (c times the identity) or a "
            "square matrix of numbers of constants."
        ),
        "anyOf": [
            {"const": "identity"},
            {"$ref": "#/$defs/number"},
            {"$ref": "#/$defs/matrix"},
        ],
    },
    "pole": {
        "description": (
            "A closed-loop pole: a real number, or a complex pole as a pair [re, im]. "
            "Complex poles come in conjugate pairs."
        ),
        "anyOf": [
            {"$ref": "#/$defs/number"},
            {
                "type": "array",
                "prefixItems": [{"$ref": "#/$defs/number"}, {"$ref": "#/$defs/number"}],
                "minItems": 2,
                "maxItems": 2,
            },
        ],
    },
}

#: ``time``: the plant's time domain (lpvtool.spec.time); kept to this one key.
_TIME: dict[str, Any] = {
    "type": "object",
    "description": (
        "The time domain. continuous (the default): dx/dt = A x + B u. discrete, with "
        "sample_time Ts > 0 in seconds: x[k+1] = A x[k] + B u[k], z[k] = C x[k] + D u[k]; "
        "parameter rates are then per step (rate_per_step)."
    ),
    "required": ["domain"],
    "additionalProperties": False,
    "properties": {
        "domain": {
            "enum": ["continuous", "discrete"],
            "description": "continuous (dx/dt) or discrete (x[k+1], with sample_time).",
        },
        "sample_time": {
            "$ref": "#/$defs/number",
            "description": "Ts in seconds, > 0; required for, and only for, discrete.",
        },
    },
}

_MODEL: dict[str, Any] = {
    "type": "object",
    "description": (
        "The LPV plant dx/dt = A(θ) x + B(θ) u + Bw(θ) w, z = C(θ) x + D(θ) u + Dw(θ) w "
        "(x[k+1] = A(θ) x[k] + ... on a discrete-time plant, see time). "
        "Entries are numbers or expressions in the constants and parameters."
    ),
    "required": ["A", "B"],
    "additionalProperties": False,
    "properties": {
        "A": {"$ref": "#/$defs/matrix", "description": "State matrix A(θ), n×n."},
        "B": {"$ref": "#/$defs/matrix", "description": "Input matrix B(θ), n×m."},
        "C": {
            "$ref": "#/$defs/matrix",
            "description": (
                "Regulated-output matrix C(θ), p×n; p is its row count. Default: I (n×n)."
            ),
        },
        "D": {
            "$ref": "#/$defs/matrix",
            "description": "Feedthrough from u to z, p×m. Default: 0.",
        },
        "Bw": {
            "$ref": "#/$defs/matrix",
            "description": (
                "Disturbance input matrix, n×l; its column count l fixes the number of "
                "disturbances. Default: B (the disturbance enters like u)."
            ),
        },
        "Dw": {
            "$ref": "#/$defs/matrix",
            "description": (
                "Feedthrough from w to z, p×l. Default: D when l = m, otherwise 0 (p×l)."
            ),
        },
    },
}

_SYNTHESIS_ONLY: dict[str, Any] = {
    k: False for k in ("objective", "gamma", "max_gain", "region", "x0", "initial_states")
}

_DESIGN: dict[str, Any] = {
    "type": "object",
    "description": "How the vertex gains K_i (u = -K_i x at vertex i) are obtained.",
    "required": ["method"],
    "additionalProperties": False,
    "properties": {
        "method": {
            "enum": list(DESIGN_METHODS),
            "description": (
                "lqr: an LQR design at each vertex with weights Q and R; place: pole "
                "placement at each vertex; gains: the K_i are given; synthesis: the K_i "
                "and their certificate from one convex problem (Y_i = K_i Q); none: no "
                "feedback, K_i = 0 (analysis of a closed loop given as A(θ))."
            ),
        },
        "Q": {
            "$ref": "#/$defs/weight",
            "description": (
                "lqr only: state weight, n×n symmetric positive semidefinite. Default: identity."
            ),
        },
        "R": {
            "$ref": "#/$defs/weight",
            "description": (
                "lqr, and synthesis with lq_cost: input weight, m×m symmetric positive "
                "definite. Default: identity."
            ),
        },
        "objective": {
            "enum": list(SYNTHESIS_OBJECTIVES),
            "description": (
                "synthesis only: l2_gain (minimise γ of (23); with gamma, reach it), lq_cost "
                "(minimise the guaranteed bound of J = ∫ xᵀΠx + uᵀRu dt), decay (maximise "
                "the decay rate), feasible (reach gamma, or stabilise within region) or "
                "actuator_region (gains whose certified region under input_bounds contains "
                "initial_states). Default: l2_gain."
            ),
        },
        "gamma": {
            "$ref": "#/$defs/number",
            "description": (
                "synthesis only: γ > 0 to reach (l2_gain, feasible) or to impose as well "
                "(lq_cost, decay)."
            ),
        },
        "max_gain": {
            "$ref": "#/$defs/number",
            "description": "synthesis only: κ > 0, a bound on every ‖K_i‖₂.",
        },
        "x0": {
            "type": "array",
            "items": {"$ref": "#/$defs/number"},
            "minItems": 1,
            "description": (
                "synthesis with lq_cost only: the initial state x0 (n numbers); the synthesis "
                "then minimises the bound J ≤ x0ᵀ Q⁻¹ x0 instead of tr Q⁻¹."
            ),
        },
        "initial_states": {
            "oneOf": [
                {"const": "scenarios"},
                {
                    "type": "object",
                    "additionalProperties": {
                        "type": "array",
                        "items": {"$ref": "#/$defs/number"},
                        "minItems": 2,
                        "maxItems": 2,
                    },
                },
            ],
            "description": (
                "synthesis with actuator_region only: the states the certified region must "
                "contain: scenarios (the x0 of every simulation scenario, around its own "
                "equilibrium; the default) or a box {state: [lo, hi], ...} of every state, "
                "around the origin (regulation)."
            ),
        },
        "region": {
            "type": "object",
            "additionalProperties": False,
            "description": (
                "synthesis only: an LMI region for the closed-loop poles (Chilali–Gahinet)."
            ),
            "properties": {
                "decay": {
                    "$ref": "#/$defs/number",
                    "description": "Re λ < −decay (≥ 0); also a decay rate for every θ(t).",
                },
                "damping": {
                    "$ref": "#/$defs/number",
                    "description": "damping ratio > ζ, 0 < ζ < 1 (a conic sector).",
                },
                "max_speed": {
                    "$ref": "#/$defs/number",
                    "description": "|λ| < max_speed (> 0), a disk at the origin.",
                },
                "center": {
                    "$ref": "#/$defs/number",
                    "description": (
                        "discrete plants only: the real centre c of the disk |z − c| < max_speed."
                    ),
                },
            },
        },
        "poles": {
            "type": "array",
            "items": {"$ref": "#/$defs/pole"},
            "minItems": 1,
            "description": "place only (required): the n closed-loop poles wanted at every vertex.",
        },
        "gains": {
            "type": "array",
            "items": {"$ref": "#/$defs/matrix"},
            "minItems": 1,
            "description": (
                "gains only (required): one K_i (m×n) per vertex, 2^q in all, in the vertex "
                "order of the paper's eq. (8). Entries are numbers or expressions of constants."
            ),
        },
    },
    "allOf": [
        {
            "if": {"properties": {"method": {"const": "lqr"}}},
            "then": {"properties": {"poles": False, "gains": False, **_SYNTHESIS_ONLY}},
        },
        {
            "if": {"properties": {"method": {"const": "place"}}},
            "then": {
                "required": ["poles"],
                "properties": {"Q": False, "R": False, "gains": False, **_SYNTHESIS_ONLY},
            },
        },
        {
            "if": {"properties": {"method": {"const": "gains"}}},
            "then": {
                "required": ["gains"],
                "properties": {"Q": False, "R": False, "poles": False, **_SYNTHESIS_ONLY},
            },
        },
        {
            "if": {"properties": {"method": {"const": "none"}}},
            "then": {
                "properties": {
                    "Q": False,
                    "R": False,
                    "poles": False,
                    "gains": False,
                    **_SYNTHESIS_ONLY,
                },
            },
        },
        {
            "if": {"properties": {"method": {"const": "synthesis"}}},
            "then": {"properties": {"Q": False, "poles": False, "gains": False}},
        },
    ],
}

_ANALYSIS: dict[str, Any] = {
    "type": "object",
    "description": "Settings of the LMI tests.",
    "additionalProperties": False,
    "properties": {
        "gamma": {
            "$ref": "#/$defs/number",
            "description": (
                "The L2-gain bound γ > 0 to test (Theorem 3.2, inequality (23)). "
                "Absent: only γ_min is computed."
            ),
        },
        "Pi": {
            "$ref": "#/$defs/weight",
            "description": (
                "The weight Π of the LQ criterion J = ∫ xᵀ Π x dt, n×n symmetric positive "
                "definite (inequality (22)). Default: identity."
            ),
        },
        "conditions": {
            "enum": list(CONDITION_REQUESTS),
            "description": (
                "The finite LMI conditions of the closed-loop tests. auto (default): vertex "
                "where they are exact, else the Bernstein relaxation (degree ≤ 2 per "
                "parameter, elevated by `elevate`). pairwise (Tanaka–Ikeda–Wang) and "
                "all_pairs are used when they are a proof for the plant's class."
            ),
        },
        "elevate": {
            "oneOf": [
                {"type": "integer", "minimum": 0},
                {
                    "type": "object",
                    "propertyNames": {"$ref": "#/$defs/name"},
                    "additionalProperties": {"type": "integer", "minimum": 0},
                },
            ],
            "description": (
                "Degree elevation k of the Bernstein relaxation: one integer for every "
                "parameter, or a mapping parameter → k (absent parameters: 0). Each step "
                "refines the relaxation; the LMI count is Π (3 + k)."
            ),
        },
        "tolerance": {
            "$ref": "#/$defs/number",
            "description": (
                "Where the adaptive refinement stops: proven / floor ≤ 1 + tolerance (the "
                "common-Q floor on the grid; the PDLF floor for the rate-bounded tests). "
                "A number ≥ 0; default 0.02. check --tolerance overrides it."
            ),
        },
    },
}

_BOUND: dict[str, Any] = {
    "anyOf": [{"$ref": "#/$defs/number"}, {"type": "null"}],
    "description": "A bound (a number or an expression of constants), or null for an open side.",
}
_RANGE: dict[str, Any] = {
    "type": "array",
    "prefixItems": [_BOUND, _BOUND],
    "minItems": 2,
    "maxItems": 2,
    "description": "[lower, upper] with lower < upper.",
}
_INPUT_BOUNDS: dict[str, Any] = {
    "description": (
        "The physical range of each input, e.g. {u: [0, 1]} for a duty cycle: "
        "{input: [lower, upper]}, one [lower, upper] for every input, or one pair per "
        "input. lpvtool simulate warns when a run's u leaves it and draws the limits; check "
        "certifies the region of the loop inside which u never leaves it (the test under "
        "actuator limits); saturation, per scenario, clips u."
    ),
    "anyOf": [
        {"type": "object", "additionalProperties": _RANGE},
        _RANGE,
        {"type": "array", "items": _RANGE, "minItems": 1},
    ],
}

_STATE_BOUNDS: dict[str, Any] = {
    "description": (
        "A box of states, e.g. {v_c: [0, 30], i_L: [0, 10]}, in the forms of input_bounds "
        "(null for an open side). check reports the volume of the certified region under "
        "actuator limits relative to it; nothing is constrained by it."
    ),
    "anyOf": [
        {"type": "object", "additionalProperties": _RANGE},
        _RANGE,
        {"type": "array", "items": _RANGE, "minItems": 1},
    ],
}

_DISCRETIZE: dict[str, Any] = {
    "type": "object",
    "required": ["sample_time"],
    "additionalProperties": False,
    "description": (
        "Discretise the continuous plant with a zero-order hold at sample_time: "
        "x[k+1] = A_d x[k] + B_d u[k] with A_d = exp(A Ts), B_d = ∫₀^Ts exp(A s) ds B. "
        "The discrete model is a polynomial in θ with a rigorous remainder (docs/theory.md)."
    ),
    "properties": {
        "sample_time": {
            "$ref": "#/$defs/number",
            "description": "Ts in seconds, > 0 (a number or an expression of constants).",
        },
        "method": {"enum": list(DISCRETIZE_METHODS), "description": "zoh (the default)."},
        "degree": {
            "type": "integer",
            "minimum": 1,
            "maximum": 8,
            "description": "Interpolation degree in each parameter of A (default 2).",
        },
        "cells": {
            "type": "integer",
            "minimum": 1,
            "maximum": 256,
            "description": (
                "Cells of the box, bisected where the remainder is largest, along "
                "parameters of A (default 16; an A free of θ stays one cell)."
            ),
        },
        "max_remainder": {
            "$ref": "#/$defs/number",
            "description": (
                "The largest remainder entry on A_d accepted (default 1e-3); above it the "
                "spec is refused (exit 2) with a suggestion."
            ),
        },
    },
}

#: The JSON Schema of a spec file; a plain JSON-ready dict (treat as read-only).
SPEC_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": "urn:lpvtool:spec:1",
    "title": "lpvtool plant spec",
    "description": (
        "A polytopic LPV plant with its parameter box, the vertex design and the "
        "analysis settings (Galindo, 'LPV control for LPV systems: a vertex design "
        "approach'). Written in YAML; this schema describes the YAML data."
    ),
    "type": "object",
    "required": ["name", "parameters", "states", "inputs", "model", "design"],
    "additionalProperties": False,
    "properties": {
        "name": {"type": "string", "minLength": 1, "description": "Short name of the plant."},
        "description": {"type": "string", "description": "Free text: source, equation numbers."},
        "constants": {
            "type": "object",
            "propertyNames": {"$ref": "#/$defs/name"},
            "additionalProperties": {"$ref": "#/$defs/number"},
            "description": (
                "Named numeric constants, evaluated in order; each may use the earlier "
                "ones. They are substituted exactly into the model."
            ),
        },
        "parameters": {
            "type": "object",
            "minProperties": 1,
            "propertyNames": {"$ref": "#/$defs/name"},
            "additionalProperties": {
                "oneOf": [
                    {"$ref": "#/$defs/range"},
                    {
                        "type": "object",
                        "required": ["range"],
                        "additionalProperties": False,
                        "properties": {
                            "range": {
                                "$ref": "#/$defs/range",
                                "description": "The box [min, max] of the parameter.",
                            },
                            "rate": {
                                "oneOf": [
                                    {"$ref": "#/$defs/number"},
                                    {
                                        "type": "array",
                                        "prefixItems": [
                                            {"$ref": "#/$defs/number"},
                                            {"$ref": "#/$defs/number"},
                                        ],
                                        "minItems": 2,
                                        "maxItems": 2,
                                    },
                                ],
                                "description": (
                                    "Rate bound in the parameter's units per second: r ≥ 0 "
                                    "(|dθ/dt| ≤ r) or [lo, hi] (lo ≤ dθ/dt ≤ hi). Without it "
                                    "the parameter may vary arbitrarily fast. Continuous-time "
                                    "plants only."
                                ),
                            },
                            "rate_per_step": {
                                "oneOf": [
                                    {"$ref": "#/$defs/number"},
                                    {
                                        "type": "array",
                                        "prefixItems": [
                                            {"$ref": "#/$defs/number"},
                                            {"$ref": "#/$defs/number"},
                                        ],
                                        "minItems": 2,
                                        "maxItems": 2,
                                    },
                                ],
                                "description": (
                                    "Discrete-time plants only: the bound per sample, r ≥ 0 "
                                    "(|θ[k+1] − θ[k]| ≤ r) or [lo, hi]."
                                ),
                            },
                        },
                    },
                ],
            },
            "description": (
                "The scheduling parameters θ_1..θ_q, in this order, each with its box "
                "[min, max], or {range: [min, max], rate: ...} with a rate bound. The "
                "polytope has 2^q vertices."
            ),
        },
        "states": {
            "$ref": "#/$defs/names",
            "description": "Names of the states x; their count is n.",
        },
        "inputs": {
            "$ref": "#/$defs/names",
            "description": "Names of the control inputs u; their count is m.",
        },
        "outputs": {
            "$ref": "#/$defs/names",
            "description": "Names of the regulated outputs z (p of them). Default: z1..zp.",
        },
        "disturbances": {
            "$ref": "#/$defs/names",
            "description": "Names of the disturbance inputs w (l of them). Default: w1..wl.",
        },
        "input_bounds": _INPUT_BOUNDS,
        "time": _TIME,
        "state_bounds": _STATE_BOUNDS,
        "model": _MODEL,
        "design": _DESIGN,
        "analysis": _ANALYSIS,
        "scheduling": {
            "type": "object",
            "description": (
                "Scheduling variables computed from the parameters (fictitious parameters, "
                "Remark 2.1.1), name → expression, e.g. {rho: '1/R'}. The controller is "
                "scheduled on them; their bounds come from interval arithmetic."
            ),
            "additionalProperties": {"type": ["string", "number"]},
        },
        "simulations": {
            "type": "object",
            "description": (
                "Scenarios for lpvtool simulate, validated by the loader (see docs/simulation.md)."
            ),
        },
        "discretize": _DISCRETIZE,
    },
    "$defs": _DEFS,
}
