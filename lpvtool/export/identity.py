"""The certificate's identity: which spec, which options, which report, what was proven.

Every exported file carries it twice, as constants and as a comment block, so that
code running on a target can be traced to the proof it relies on:

- the sha256 of the spec file's bytes;
- the sha256 of the options of the check, written as canonical JSON (sorted keys, no
  spaces; the text itself is in the files, so the hash can be recomputed);
- the sha256 of the JSON report, as ``lpvtool check SPEC --json`` prints it with those
  options (the export writes that report beside the code). The report holds solver
  wall-clock times, so a rerun's bytes differ: a second hash, of the report without
  its timing keys (canonical JSON), is the one a third party re-running the check
  can reproduce;
- the verdict, each test's status, γ, and the rates of θ the certificates assume.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = [
    "TIMING_KEYS",
    "CertificateIdentity",
    "canonical_options",
    "identity_of",
    "report_text",
    "untimed_report_text",
]

#: Keys of the report whose values are measured wall-clock times, not results.
TIMING_KEYS = frozenset({"seconds", "solve_seconds", "elapsed"})


def canonical_options(options: Mapping[str, Any]) -> str:
    """The options as canonical JSON: sorted keys, no spaces, strict floats."""
    return json.dumps(dict(options), sort_keys=True, separators=(",", ":"), allow_nan=False)


def report_text(report: Mapping[str, Any]) -> str:
    """The report's bytes as ``check --json`` prints them and ``check -o`` writes them."""
    return json.dumps(report, indent=2, allow_nan=False) + "\n"


def _untimed(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {k: _untimed(v) for k, v in x.items() if k not in TIMING_KEYS}
    if isinstance(x, list):
        return [_untimed(v) for v in x]
    return x


def untimed_report_text(report: Mapping[str, Any]) -> str:
    """The report without its timing keys, as canonical JSON: reproducible by a rerun."""
    return json.dumps(_untimed(report), sort_keys=True, separators=(",", ":"), allow_nan=False)


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


@dataclass(frozen=True)
class CertificateIdentity:
    """What the exported controller's certificate is, and how to find it again."""

    name: str
    version: str
    spec_file: str
    spec_sha256: str
    options: str
    options_sha256: str
    report_file: str
    report_sha256: str
    #: sha256 of :func:`untimed_report_text`.
    report_untimed_sha256: str
    verdict: str
    #: (test name, status, γ or None) of every test of the report, in report order.
    tests: tuple[tuple[str, str, float | None], ...]
    gamma: float | None
    #: (parameter, "arbitrary" or "[lo, hi] per second") for each θ_j.
    rates: tuple[tuple[str, str], ...]
    #: One line per equilibrium of the test under actuator limits (not counted), if any.
    regions: tuple[str, ...] = ()
    #: The time domain the certificate is about: how often the law must run.
    timing: str = "continuous time: the certificate assumes u = −K(θ)x at every instant"
    sample_time: float | None = None

    @property
    def certified(self) -> bool:
        """True only when the check's verdict is ``certified``."""
        return self.verdict == "certified"

    def first_line(self) -> str:
        """The first line of every generated file: certified, or UNCERTIFIED and why."""
        if self.certified:
            return (
                f"CERTIFIED: lpvtool check gave the verdict certified for {self.spec_file} "
                f"(spec sha256 {self.spec_sha256[:16]}…) with the options below"
            )
        return (
            f"UNCERTIFIED: lpvtool check gave the verdict {self.verdict} for {self.spec_file}; "
            "exported with --allow-uncertified; no certificate covers this controller"
        )

    def comment_lines(self) -> list[str]:
        """The comment block (without comment markers), first line included."""
        tests = "; ".join(
            f"{name} {status}" + (f" (γ = {g:.17g})" if g is not None else "")
            for name, status, g in self.tests
        )
        rates = ", ".join(f"{p}: {r}" for p, r in self.rates)
        return [
            self.first_line(),
            f"Exported by lpvtool {self.version} from the spec {self.name}.",
            "Certificate identity:",
            f"  spec file      {self.spec_file}",
            f"  spec sha256    {self.spec_sha256}",
            f"  options        {self.options}",
            f"  options sha256 {self.options_sha256}",
            f"  report         {self.report_file} (the bytes of `lpvtool check --json`)",
            f"  report sha256  {self.report_sha256}",
            f"  untimed sha256 {self.report_untimed_sha256} (the report without timings, "
            "canonical JSON: a rerun of the check reproduces it)",
            f"  verdict        {self.verdict}",
            f"  tests          {tests}",
            f"  gamma          {'none tested' if self.gamma is None else f'{self.gamma:.17g}'}",
            f"  rates assumed  {rates}",
            f"  time           {self.timing}",
        ] + [f"  under limits   {line}" for line in self.regions]

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "certified": self.certified,
            "verdict": self.verdict,
            "spec_file": self.spec_file,
            "spec_sha256": self.spec_sha256,
            "options": json.loads(self.options),
            "options_canonical": self.options,
            "options_sha256": self.options_sha256,
            "report_file": self.report_file,
            "report_sha256": self.report_sha256,
            "report_untimed_sha256": self.report_untimed_sha256,
            "tests": [{"name": n, "status": s, "gamma": g} for n, s, g in self.tests],
            "gamma": self.gamma,
            "rates": [{"parameter": p, "rate": r} for p, r in self.rates],
            "time": self.timing,
            "sample_time": self.sample_time,
            "lpvtool_version": self.version,
        }


def _rate_text(rate: tuple[float, float] | None, per: str = "per second") -> str:
    if rate is None:
        return "arbitrary (the certificates hold for arbitrarily fast θ)"
    return f"[{rate[0]:.17g}, {rate[1]:.17g}] {per}"


def identity_of(
    *,
    spec_sha256: str,
    spec_file: str,
    options: Mapping[str, Any],
    report: Mapping[str, Any],
    report_file: str,
    rates: Sequence[tuple[str, tuple[float, float] | None]],
    version: str,
) -> CertificateIdentity:
    """The identity of the check behind an export (``spec_sha256``: of the file's bytes)."""
    options_text = canonical_options(options)
    tests = tuple(
        (str(t["name"]), str(t["status"]), t.get("gamma")) for t in report.get("tests", [])
    )
    gammas = [g for _, _, g in tests if g is not None]
    time = report.get("time") or {}
    ts = time.get("sample_time") if time.get("domain") == "discrete" else None
    timing = (
        {}
        if ts is None
        else {
            "timing": f"discrete time, Ts = {ts:.17g} s: call the law once per sample, with x[k] "
            "and θ[k] sampled at t = k·Ts and u held until the next sample",
            "sample_time": float(ts),
        }
    )
    return CertificateIdentity(
        name=str(report.get("name", "")),
        version=version,
        spec_file=spec_file,
        spec_sha256=spec_sha256,
        options=options_text,
        options_sha256=_sha256(options_text.encode("utf-8")),
        report_file=report_file,
        report_sha256=_sha256(report_text(report).encode("utf-8")),
        report_untimed_sha256=_sha256(untimed_report_text(report).encode("utf-8")),
        verdict=str(report.get("verdict", "inconclusive")),
        tests=tests,
        gamma=gammas[0] if gammas else None,
        rates=tuple(
            (p, _rate_text(r, "per second" if ts is None else "per step")) for p, r in rates
        ),
        regions=_region_lines(report),
        **timing,  # type: ignore[arg-type]
    )


def _region_lines(report: Mapping[str, Any]) -> tuple[str, ...]:
    """The report's regions under actuator limits, one line each (not counted)."""
    part = report.get("actuator_limits") or {}
    out = []
    for r in part.get("regions", []):
        line = f"{r['equilibrium']}: {str(r['status']).replace('_', ' ')}"
        size = r.get("size")
        if r.get("status") == "certified" and size:
            axes = ", ".join(f"{a:.6g}" for a in size["semi_axes"])
            line += f", semi-axes {axes} around x_eq (not counted in the verdict)"
        out.append(line)
    return tuple(out)
